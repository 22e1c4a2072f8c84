"""Freeze the golden outputs of the model code (run once, on the code before a refactor).

- batches_<task>.pt: two fixed training batches per task (the default recipe's data settings, clean copies),
  and the data's channel ranges;
- losses.json: for every committed recipe, every logged loss term of ``_losses`` on both batches, in training
  (stage train) and evaluation (stage val) mode, with weights filled as a pure function of each parameter's name
  (:func:`fill_by_name`), so a module whose parameters are renamed or reordered can be given the same weights;
- generate_<task>.pt: ``generate()`` of both committed exports for fixed seeds, specs and samplers.

    python tests/golden/freeze.py
"""

from __future__ import annotations

import json
import sys
import zlib
from pathlib import Path

import torch
import yaml

ROOT = Path(__file__).resolve().parents[2]
OUT = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT))


def fill_by_name(named: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """name -> a tensor of the same shape, uniform in +-1/sqrt(fan_in), seeded by crc32(name)."""
    out = {}
    for name, p in named.items():
        g = torch.Generator().manual_seed(zlib.crc32(name.encode()))
        fan_in = p[0].numel() if p.ndim > 1 else max(p.numel(), 1)
        bound = 1.0 / fan_in ** 0.5
        out[name] = (torch.rand(p.shape, generator=g, dtype=torch.float64) * 2 - 1).mul(bound).to(p.dtype)
    return out


def recipes() -> list[Path]:
    rec = ROOT / "recipes"
    return sorted(p for p in rec.rglob("*.yaml") if p.parent.name != "shared")


def main() -> None:
    from datamodules import WeakLabelDataModule
    from weaklfd.module import WeakLabelModule
    from weaklfd.nn.regularizers import LatentRegularizer
    from weaklfd.pretrained import WeakLabelModel

    data = ROOT / "weak-label-lfd"
    batches = {}
    for task in ("dabbing", "pouring"):
        dm = WeakLabelDataModule(path=str(data), task=task, batch_size=8, copies=1, pan_rotation=0.0)
        dm.setup("fit")
        it = iter(dm.train_dataloader())
        two = [next(it), next(it)]
        for b in two:
            assert torch.equal((b["image"] * 255).round() / 255, b["image"])
        batches[task] = {
            "batches": [{k: (v * 255).round().to(torch.uint8) if k == "image" else v for k, v in b.items()} for b in two],
            "channel_min": dm.normalizer.minimum.clone(), "channel_max": dm.normalizer.maximum.clone(),
            "group_sizes": list(dm.group_sizes), "group_axes": list(dm.group_axes), "trajectory_shape": list(dm.trajectory_shape),
        }
        torch.save(batches[task], OUT / f"batches_{task}.pt")

    losses = {}
    for recipe in recipes():
        cfg = yaml.safe_load(recipe.read_text())
        model = dict(cfg.get("model") or {})
        task = cfg["data"]["task"]
        b = batches[task]
        model["regularizer"] = LatentRegularizer.from_config(model.get("regularizer") or {"class_path": "weaklfd.nn.GaussianKL"})
        module = WeakLabelModule(task=task, group_sizes=b["group_sizes"], group_axes=b["group_axes"],
                                 trajectory_shape=tuple(b["trajectory_shape"]), **model)
        params = dict(module.named_parameters())
        module.load_state_dict({**module.state_dict(), **fill_by_name(params)})
        module.channel_min.copy_(b["channel_min"])
        module.channel_max.copy_(b["channel_max"])
        record = {"parameters": {k: list(v.shape) for k, v in params.items()}, "steps": []}
        for mode, stage in (("train", "train"), ("eval", "val")):
            module.train(mode == "train")
            for idx, batch in enumerate(b["batches"]):
                batch = {k: v.float() / 255 if k == "image" else v for k, v in batch.items()}
                with torch.no_grad():
                    loss, logs = module._losses(batch, stage, idx)
                    step = {"mode": mode, "batch": idx, "loss": float(loss),
                            "logs": {k: float(v) for k, v in logs.items() if not k.startswith("_")}}
                    if module.regularizer.adversarial:
                        d, acc = module.regularizer.discriminator_loss(logs["_c"], module._noise("disc", idx))
                        step["disc_loss"] = float(d)
                record["steps"].append(step)
        losses[str(recipe.relative_to(ROOT))] = record
        print(recipe.relative_to(ROOT), record["steps"][0]["loss"])
    (OUT / "losses.json").write_text(json.dumps(losses, indent=1) + "\n")

    specs = {"dabbing": [{}, {0: 0}, {2: 1}, {2: 1, 3: 1, 4: 1}, {0: 0, 2: 1, 3: 1, 4: 1}],
             "pouring": [{}, {0: 1}, {1: 1}, {0: 0, 1: 1, 2: 1}]}
    for task in ("dabbing", "pouring"):
        model = WeakLabelModel.from_pretrained(str(ROOT / "models" / task))
        images = sorted((ROOT / "models" / task / "examples").glob("*.png"))[:2]
        out = {}
        for k, path in enumerate(images):
            from weaklfd.pretrained import _to_image_tensor

            image, _ = _to_image_tensor(str(path))
            for s, spec in enumerate(specs[task]):
                for sampler in ("paper", "conditional", "product", "mixture"):
                    if sampler != "paper" and len(spec) < 2 and sampler != "mixture":
                        continue
                    if sampler == "mixture" and not model.module.has_demo_codes:
                        continue
                    gen = model.module.generate(image, spec, n=3, seed=7 + s, sampler=sampler)
                    out[f"{path.name}|{json.dumps(spec)}|{sampler}"] = torch.cat([gen["positions"], gen["efforts"]], -1).clone()
        torch.save(out, OUT / f"generate_{task}.pt")
        print(task, len(out))


if __name__ == "__main__":
    main()
