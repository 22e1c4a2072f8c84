"""The network and its loss terms compute what the model code computed before they were split apart.

tests/golden/ holds, from the code before the split (``git show f555871:tests/golden/freeze.py``): every
committed recipe's loss terms on two fixed batches per task (weights a pure function of each parameter's old
name), and ``generate()`` of both committed exports as they were then (both have since been replaced under
``models/``: the frozen ones are kept in tests/golden/exports/). Old parameter names reach the new module through the same
mapping that loads old checkpoints (:func:`weaklfd.model.upgrade.upgrade_state`).
"""

from __future__ import annotations

import json
import zlib
from pathlib import Path

import pytest
import torch
import yaml

from weaklfd.model.upgrade import upgrade_state
from weaklfd.module import WeakLabelModule

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = ROOT / "tests" / "golden"
LOSSES = json.loads((GOLDEN / "losses.json").read_text())


pytestmark = pytest.mark.usefixtures("one_torch_thread")  # the outputs were frozen with one torch thread

# the outputs were frozen with AVX2 kernels: other kernels (AVX512) sum in another order, so there the comparison
# allows float32 round-off instead of asking for the same bits
FROZEN_ON = "AVX2"
BITWISE = torch.backends.cpu.get_cpu_capability() == FROZEN_ON
ROUND_OFF = 1e-4  # relative: float32 round-off, grown through the network


def frozen(value: float, rel: float = 0.0):
    """``value`` exactly (or within ``rel``) on the freeze's kernels; within float32 round-off on others."""
    if BITWISE:
        return pytest.approx(value, rel=rel, abs=0.0) if rel else value
    return pytest.approx(value, rel=max(rel, ROUND_OFF), abs=1e-6)


def fill_by_name(shapes: dict[str, list[int]]) -> dict[str, torch.Tensor]:
    """As the freezing script: name -> uniform in +-1/sqrt(fan_in), seeded by crc32(name)."""
    out = {}
    for name, shape in shapes.items():
        g = torch.Generator().manual_seed(zlib.crc32(name.encode()))
        fan_in = (torch.Size(shape)[1:].numel() if len(shape) > 1 else max(torch.Size(shape).numel(), 1))
        out[name] = (torch.rand(shape, generator=g, dtype=torch.float64) * 2 - 1).mul(1.0 / fan_in ** 0.5).float()
    return out


# loss terms a committed recipe gained after the freeze: left out here, tested on their own
AFTER_FREEZE = {"pour_transport": "tests/unit/test_pour_transport.py"}
# settings a frozen term gained in the recipes after the freeze: computed here as they were frozen, the new form
# tested on its own (tests/unit/test_effort_swap.py)
FROZEN_SETTINGS = {"transport": {"swap_efforts": "none", "rows": None}, "press_transport": {"swap_efforts": "none", "weight": 10.0, "rows": None}}
# network settings a recipe changed after the freeze: built here as they were frozen (the frozen weights have that shape)
FROZEN_NETWORK = {"recipes/vae_weak.yaml": {"decoder_width": 64, "keypoint_norm": False, "image_code_detached": False, "image_code_norm": True,
                                             "keypoint_pool": 1}}
FROZEN_NETWORK |= {f"recipes/pouring/{variant}.yaml": {"decoder_width": 64, "keypoint_norm": False, "image_code_detached": False}
                   for variant in ("vae", "vae_weak", "aae", "aae_weak", "gs", "gs_weak")}


def frozen_terms(losses: list[dict], golden: dict) -> list[dict]:
    """A recipe's loss terms that the freeze computed; a term it did not compute must be one of AFTER_FREEZE."""
    from weaklfd.losses import TERMS

    logged = {k.split("/", 1)[1] for step in golden["steps"] for k in step["logs"]}
    kept = []
    for spec in losses:
        name = TERMS[spec["class_path"].rsplit(".", 1)[1]].name
        assert name in logged or name in AFTER_FREEZE, f"{name}: not frozen, and not listed in AFTER_FREEZE"
        if name in logged:
            init_args = {**(spec.get("init_args") or {}), **FROZEN_SETTINGS.get(name, {})}
            kept.append({**spec, "init_args": init_args})
    return kept


def module_of(recipe: str, batches: dict, golden: dict | None = None) -> WeakLabelModule:
    cfg = yaml.safe_load((ROOT / recipe).read_text())
    model = dict(cfg["model"])
    if golden is not None and recipe in FROZEN_NETWORK:
        model["network"] = {**model["network"], **FROZEN_NETWORK[recipe]}
    if golden is not None and "losses" in model:
        model["losses"] = frozen_terms(model["losses"], golden)
    return WeakLabelModule(task=cfg["data"]["task"], group_sizes=batches["group_sizes"], group_axes=batches["group_axes"],
                           trajectory_shape=tuple(batches["trajectory_shape"]), **model)


@pytest.mark.parametrize("recipe", sorted(LOSSES))
def test_every_recipe_computes_the_frozen_loss_terms(recipe):
    golden = LOSSES[recipe]
    cfg = yaml.safe_load((ROOT / recipe).read_text())
    batches = torch.load(GOLDEN / f"batches_{cfg['data']['task']}.pt", weights_only=True)
    module = module_of(recipe, batches, golden)
    weak = module.weak_labels is not None
    state = upgrade_state(fill_by_name(golden["parameters"]), {"gamma": 1.0 if weak else 0.0})
    missing, unexpected = module.load_state_dict({**module.state_dict(), **state}, strict=False)
    assert not unexpected and set(state) | {k for k, _ in module.named_buffers(prefix="")} >= {k for k, _ in module.named_parameters()}
    module.net.channel_min.copy_(batches["channel_min"])
    module.net.channel_max.copy_(batches["channel_max"])
    for step in golden["steps"]:
        module.train(step["mode"] == "train")
        batch = {k: v.float() / 255 if k == "image" else v for k, v in batches["batches"][step["batch"]].items()}
        stage = "train" if step["mode"] == "train" else "val"
        with torch.no_grad():
            loss, logs, c = module._losses(batch, stage, step["batch"])
        # bitwise: the same operations in the same order; but the press transport's statics, in closed form since
        # (weaklfd.robot.fast_fk), and so the total: float round-off
        expected = {k: v for k, v in step["logs"].items() if not (k.endswith("/ce") and not weak)}  # no heads without labels
        press = any("press_transport" in k for k in expected)
        assert float(loss) == frozen(step["loss"], 1e-6 if press else 0.0), (stage, step["batch"])
        got = {k: float(v) for k, v in logs.items()}
        assert got.keys() == expected.keys()
        for k, v in expected.items():
            assert got[k] == frozen(v, 1e-5 if press and ("press_transport" in k or k.endswith("/loss")) else 0.0), k
        if "disc_loss" in step:
            disc, _ = module.losses["latent_regularization"].discriminator_loss(c, module._noise("disc", step["batch"]))
            assert float(disc.detach()) == frozen(step["disc_loss"])


# exports frozen then and since replaced under models/: the frozen one's weights and examples, kept here
FROZEN_EXPORTS = {"dabbing": GOLDEN / "exports" / "dabbing", "pouring": GOLDEN / "exports" / "pouring"}
# draws frozen again when the mixture sampler began to read its demonstrations' codes (its four-label tuples changed),
# on AVX512 kernels: compared to round-off everywhere
REFROZEN = {'dabbing-scene-100.png|{"0": 0, "2": 1, "3": 1, "4": 1}|mixture', 'dabbing-scene-101.png|{"0": 0, "2": 1, "3": 1, "4": 1}|mixture'}


@pytest.mark.parametrize("task", ["dabbing", "pouring"])
def test_the_committed_exports_generate_the_frozen_trajectories(task):
    from weaklfd.images import to_image_tensor
    from weaklfd.pretrained import WeakLabelModel

    golden = torch.load(GOLDEN / f"generate_{task}.pt", weights_only=True)
    export = FROZEN_EXPORTS.get(task, ROOT / "models" / task)
    model = WeakLabelModel.from_pretrained(str(export))
    for key, expected in golden.items():
        name, spec, sampler = key.split("|")
        image, _ = to_image_tensor(str(export / "examples" / name))
        s = list(json.loads(spec).items())
        spec = {int(g): l for g, l in s}
        seed = 7 + [json.dumps(x) for x in SPECS[task]].index(json.dumps(dict(s)))
        gen = model.net.generate(image, spec, n=3, seed=seed, sampler=sampler, emphasis=1.0)  # frozen at the paper's draws
        bitwise = BITWISE and key not in REFROZEN
        torch.testing.assert_close(torch.cat([gen["positions"], gen["efforts"]], -1), expected,
                                   rtol=0 if bitwise else ROUND_OFF, atol=0 if bitwise else 1e-3)


SPECS = {"dabbing": [{}, {"0": 0}, {"2": 1}, {"2": 1, "3": 1, "4": 1}, {"0": 0, "2": 1, "3": 1, "4": 1}],
         "pouring": [{}, {"0": 1}, {"1": 1}, {"0": 0, "1": 1, "2": 1}]}
