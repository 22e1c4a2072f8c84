"""A trained model as a Hub citizen: safetensors weights + a JSON config, loaded without unpickling.

An export folder (``weaklfd export``, :meth:`WeakLabelModel.save_pretrained`) holds:

- ``model.safetensors``: every weight and buffer of the network (:class:`~weaklfd.model.WeakLabelNet`),
  including the label Gaussians (``gauss_*``) and the data's channel ranges (``channel_min``/``channel_max``);
  nothing of training (no optimiser, no loss heads, no adversaries);
- ``config.json``: the network's configuration (``model``, a :class:`~weaklfd.model.ModelConfig`), the
  variant, the label schema and the latent axis of every group, the task, where the data came from (dataset
  card hash and provenance) and where the weights came from (checkpoint sha256, epoch); no loss weights;
- ``recipe.yaml``: the resolved training recipe, when the checkpoint's run folder has one;
- ``examples/*.png``: the held-out test scenes of the task, when a dataset folder was given.

:meth:`WeakLabelModel.from_pretrained` goes through huggingface_hub's ``ModelHubMixin``: a local
folder is read in place, anything else is a Hub repo id whose files are downloaded first. Only JSON
and safetensors are read: nothing on that path unpickles.

Usage::

    from weaklfd import WeakLabelModel
    m = WeakLabelModel.from_pretrained("models/dabbing")        # or "user/weaklfd-dabbing"
    out = m.generate("scene.png", "press softly behind the cube", num=5)
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import re
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import datasets
import numpy as np
import torch
import yaml
from huggingface_hub import ModelHubMixin, hf_hub_download
from huggingface_hub.errors import HfHubHTTPError, HFValidationError
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from datamodules.datamodule import load_local
from datamodules.staging import check_replaceable, staged_folder
from datamodules.validate import validate_dataset_dir
from weaklfd.checkpoint import read_checkpoint
from weaklfd.conditioning import check_emphasis, check_spread, drawn_emphasis, resolve_sampler
from weaklfd.errors import ConfigError, WeakLFDError
from weaklfd.hub import _one_line, _transport_errors
from weaklfd.images import to_image_tensor
from weaklfd.limits import MAX_GENERATE, MAX_MODEL_BYTES, check_count, check_file, check_fraction, check_rate_hz, read_json_file
from weaklfd.model import ModelConfig, WeakLabelNet
from weaklfd.model.upgrade import DATA, MODULE_ARGUMENTS, is_flat, network_state, upgrade_hparams
from weaklfd.provenance import FAMILIES, package_version, sha256_file, variant_name
from weaklfd.schema import TaskSchema
from weaklfd.spec import parse_spec, spec_to_indices
from weaklfd.trajectories import GeneratedTrajectories

CONFIG_FILE = "config.json"
WEIGHTS_FILE = "model.safetensors"
RECIPE_FILE = "recipe.yaml"
EXAMPLES_DIR = "examples"
FORMAT = "weaklfd-export"
FORMAT_VERSION = 2  # 1: flat hyper-parameters and the training heads (read, upgraded: weaklfd.model.upgrade)
DTYPES = {"float32": torch.float32, "float16": torch.float16}
# kept float32 in a float16 export of a model with `image_code_norm`: its image code is divided by the code's std over
# the training scenes (0.03 for the README's VAE-weak), which multiplies the encoder's float16 rounding some thirty
# times; cast whole, that model's export changed 3.0% of the heuristic labels, with the image encoder kept 0.02%
# (the encoder is 1% of that model)
NORMED_FLOAT32_MODULES = ("image_encoder",)
PAPER_URL = "https://arxiv.org/abs/2006.09107"
OPENREVIEW_URL = "https://openreview.net/forum?id=Ldau9eHU-qO"
_HUB_ID = re.compile(r"^[A-Za-z0-9][\w.-]*/[\w.-]+$")


_SAVED_CARD = """---
{{ card_data }}
---

A weaklfd model (Learning from Demonstration with Weakly Supervised Disentanglement, {{ paper_url }}),
trained on SIMULATED PR2 demonstrations. Render its full card with measured results with
`weaklfd card --model DIR --metrics metrics.json --out DIR/README.md`.
"""


class PretrainedError(WeakLFDError, ValueError):
    """An export folder or Hub repo that is missing, incomplete, or not a weaklfd model."""


def _version() -> str:
    return package_version("weaklfd", "unknown")


def model_config(hparams: dict, where: str = "the file") -> ModelConfig:
    """The network's configuration from a checkpoint's hyper-parameters (or a version-1 export's, both flat
    before the split), checked before anything is built; one PretrainedError line otherwise."""

    def build() -> ModelConfig:
        if not isinstance(hparams, dict):
            raise ConfigError(f"its hyper-parameters are a {type(hparams).__name__}, not a mapping")
        module = upgrade_hparams(hparams, "it") if is_flat(hparams) else hparams
        unknown = sorted(set(module) - MODULE_ARGUMENTS - {"_instantiator", "_class_path"})
        if unknown:
            raise ConfigError(f"unknown hyper-parameter {unknown[0]!r}")
        return ModelConfig.build(module.get("network"), **{k: module[k] for k in DATA if k in module})

    return _checked(build, where)


def _checked(build, where: str) -> ModelConfig:
    """``build()``, its configuration error as one PretrainedError line naming ``where``."""
    try:
        return build()
    except (ConfigError, TypeError, ValueError) as err:
        raise PretrainedError(f"{where} does not describe a weaklfd model: {_one_line(err)}") from None


def _network(config: ModelConfig, state: dict, where: str) -> WeakLabelNet:
    """The network of ``config`` with ``state`` loaded strictly (floats copied into float32)."""
    net = WeakLabelNet(config)
    expected = net.state_dict()
    for name, tensor in state.items():
        if not isinstance(tensor, torch.Tensor):
            raise PretrainedError(f"the weights of {where}: {name} is a {type(tensor).__name__}, not a tensor")
        if name in expected and tensor.is_floating_point() != expected[name].is_floating_point():
            raise PretrainedError(f"the weights of {where}: {name} is stored as {str(tensor.dtype)[6:]}, "
                                  f"expected {str(expected[name].dtype)[6:]}")
    bad = [name for name, tensor in state.items() if tensor.is_floating_point() and not bool(torch.isfinite(tensor).all())]
    if bad:
        raise PretrainedError(f"the weights of {where} hold NaN or inf ({len(bad)} tensors, e.g. {bad[0]}): "
                              "a diverged or damaged model cannot generate")
    try:
        net.load_state_dict(state, strict=True)
    except RuntimeError as err:
        raise PretrainedError(f"the weights of {where} do not fit its config: {_one_line(err)}") from None
    return net.eval()


def schema_record(schema: TaskSchema) -> dict:
    """The label schema as JSON: groups in axis order with their labels, axis and modality."""
    return {
        "task": schema.task,
        "groups": [{"name": g.name, "labels": list(g.labels), "axis": g.axis, "modality": g.modality} for g in schema.groups],
    }


def _data_record(datamodule_hparams: dict | None) -> dict:
    """Which dataset the model was trained on: its folder, config, build seed and card hash."""
    dm = dict(datamodule_hparams or {})
    record: dict[str, Any] = {"dataset": dm.get("path"), "config": dm.get("task"), "build_seed": dm.get("build_seed"), "simulated": None}
    card = Path(str(dm.get("path", ""))) / "README.md"
    if dm.get("path") and card.is_file():
        text = card.read_text(encoding="utf-8")
        record["card_sha256"] = hashlib.sha256(text.encode()).hexdigest()
        match = re.search(r"Built by (.+?)\. The same input", text)
        record["provenance"] = match.group(1) if match else None
        record["simulated"] = "SIMULATED" in text
    return record


def _default_mode(path: Path) -> None:
    """Give a file or folder the mode a plain open or mkdir would have (0666 / 0777 less the umask)."""
    umask = os.umask(0)
    os.umask(umask)
    path.chmod((0o777 if path.is_dir() else 0o666) & ~umask)


class WeakLabelModel(
    ModelHubMixin,
    library_name="weaklfd",
    license="mit",
    pipeline_tag="robotics",
    tags=["robotics", "learning-from-demonstration", "pr2", "disentanglement", "weak-supervision", "simulated-data"],
    paper_url=PAPER_URL,
    model_card_template=_SAVED_CARD,
):
    """A trained weak-label model: load (:func:`load_model`), generate, save, publish. The CLI, the Python API,
    the demo and the evaluation all use this class.

    Args:
        net: the trained :class:`~weaklfd.model.WeakLabelNet` (kept in eval mode).
        info: the export's metadata (``config.json`` less the network's config): variant, provenance.
    """

    def __init__(self, net: WeakLabelNet, info: dict | None = None):
        super().__init__()
        self.net = net.eval()
        self.info = dict(info) if info is not None else {}

    # ------------------------------------------------------------------------- properties
    @property
    def schema(self) -> TaskSchema:
        return self.net.schema

    @property
    def task(self) -> str:
        return self.schema.task

    @property
    def variant(self) -> str:
        return self.info.get("variant") or FAMILIES.get(self.net.config.family, self.net.config.family.lower())

    def __repr__(self) -> str:
        axes = ", ".join(f"c{g.axis}={g.name}" for g in self.schema.groups)
        return f"WeakLabelModel(task={self.task!r}, variant={self.variant!r}, axes: {axes})"

    # ------------------------------------------------------------------------- generation
    def parse(self, spec: str) -> dict[str, str]:
        """A specification in words as group -> label (see :func:`weaklfd.spec.parse_spec`)."""
        return parse_spec(spec, self.schema)

    def generate(
        self, image, spec: str | dict[str, str], num: int = 5, seed: int = 0, rate_hz: float = 10.0, sampler: str | None = None,
        spread: float = 1.0, emphasis: float | None = None,
    ) -> GeneratedTrajectories:
        """Trajectories for a scene and a specification (the paper's Algorithms 1 and 2).

        Args:
            image: the scene: an image file, a PIL image, a (128, 128, 3) uint8 RGB array or a
                (3, 128, 128) float tensor in [0, 1].
            spec: words ("press softly behind the cube") or group -> label ({"force": "soft"}).
            num: trajectories to draw.
            seed: seed of the latent draws (the same seed gives the same trajectories).
            rate_hz: control rate that maps steps to time from start in the JSON.
            sampler: how a composition is sampled (:data:`weaklfd.conditioning.SAMPLERS`); None: the default.
            spread: scale of the latent draws around their Gaussians' means: 1 the paper's
                sampling, smaller the label's more typical trajectories, 0 its typical one only.
            emphasis: how far each specified effort label (force, duration, speed) is pushed along its
                concept axis away from its group's other labels: 1 the paper's sampling, 1.5 half as far again;
                None: the task's, :func:`weaklfd.conditioning.default_emphasis`. No other group is pushed.
        """
        sampler = self.net.default_sampler if sampler is None else resolve_sampler(sampler)
        spread = check_spread(spread)
        emphasis = check_emphasis(emphasis, task=self.task)
        num = check_count(num, "num", MAX_GENERATE)
        seed = check_count(seed, "seed", 2**32 - 1, minimum=0)
        rate_hz = check_rate_hz(rate_hz)
        words = self.parse(spec) if isinstance(spec, str) else dict(spec)
        indices = spec_to_indices(words, self.schema)
        tensor, rgb = to_image_tensor(image)
        out = self.net.generate(tensor, indices, int(num), int(seed), sampler=sampler, spread=spread, emphasis=emphasis)
        emphasis = drawn_emphasis(self.schema.groups, emphasis)  # recorded as drawn
        return GeneratedTrajectories(
            task=self.task,
            spec=spec if isinstance(spec, str) else ", ".join(words.values()),
            labels=words,
            image=rgb,
            positions=out["positions"].numpy(),
            efforts=out["efforts"].numpy(),
            normalized=out["normalized"].numpy(),
            latents=out["c"].numpy(),
            effort_min=self.net.channel_min[7:].numpy().copy(),
            effort_max=self.net.channel_max[7:].numpy().copy(),
            seed=int(seed),
            rate_hz=float(rate_hz),
            sampler=sampler,
            spread=spread,
            emphasis=emphasis,
        )

    # ------------------------------------------------------------------------- saving
    def config(self, dtype: str = "float32") -> dict:
        """What ``config.json`` holds."""
        return {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "weaklfd_version": _version(),
            "task": self.task,
            "variant": self.variant,
            "dtype": dtype,
            **({"float32_modules": list(self.float32_modules())} if dtype != "float32" else {}),
            "model": self.net.config.to_dict(),
            "labels": schema_record(self.schema),
            "group_axes": {g.name: g.axis for g in self.schema.groups},
            "has_label_gaussians": self.net.has_label_gaussians,
            **{k: v for k, v in self.info.items() if k not in {"format", "format_version", "task", "variant", "dtype", "model", "hyper_parameters", "labels", "group_axes", "has_label_gaussians", "weaklfd_version", "float32_modules"}},
        }

    def float32_modules(self) -> tuple[str, ...]:
        """The top-level modules a float16 export keeps float32 (the image encoder under ``image_code_norm``)."""
        return NORMED_FLOAT32_MODULES if self.net.config.image_code_norm else ()

    def state_tensors(self, dtype: str = "float32") -> dict[str, torch.Tensor]:
        """The state dict as safetensors wants it: contiguous CPU tensors, floats cast to ``dtype``
        (but those of :meth:`float32_modules`, which stay float32)."""
        if dtype not in DTYPES:
            raise PretrainedError(f"unknown dtype {dtype!r}; choose one of {', '.join(DTYPES)}")
        keep = self.float32_modules()
        out = {}
        for name, value in self.net.state_dict().items():
            value = value.detach().cpu()
            if value.is_floating_point() and name.split(".", 1)[0] not in keep:
                value = value.to(DTYPES[dtype])
            out[name] = value.contiguous().clone()
        return out

    def _save_pretrained(self, save_directory: Path) -> None:
        dtype = getattr(self, "_save_dtype", "float32")
        save_file(self.state_tensors(dtype), str(save_directory / WEIGHTS_FILE), metadata={"format": "pt", "weaklfd": FORMAT})
        _default_mode(save_directory / WEIGHTS_FILE)  # safetensors writes its file 0600
        (save_directory / CONFIG_FILE).write_text(json.dumps(self.config(dtype), indent=2, sort_keys=True) + "\n")

    def save_pretrained(self, save_directory: str | Path, *, dtype: str = "float32", **kwargs) -> str | None:  # type: ignore[override]
        """Write ``model.safetensors`` and ``config.json`` (and a generic README.md card if the
        folder has none) into ``save_directory``.

        Args:
            save_directory: the export folder (created if missing).
            dtype: ``float32`` (exact) or ``float16`` (half the size; check it with
                :func:`label_agreement`).
            **kwargs: passed to ``ModelHubMixin.save_pretrained`` (``push_to_hub``, ``repo_id``...).
        """
        if dtype not in DTYPES:
            raise PretrainedError(f"unknown dtype {dtype!r}; choose one of {', '.join(DTYPES)}")
        self._save_dtype = dtype
        try:
            return super().save_pretrained(save_directory, **kwargs)
        finally:
            del self._save_dtype

    # ------------------------------------------------------------------------- loading
    @classmethod
    def from_pretrained(cls, pretrained_model_name_or_path: str | Path, **kwargs) -> "WeakLabelModel":  # type: ignore[override]
        """Load an export folder or a Hub repo id (``user/name``) through ``ModelHubMixin``.

        Args:
            pretrained_model_name_or_path: a local export folder, or a Hub model repo id.
            **kwargs: ``revision``, ``cache_dir``, ``token``, ``local_files_only``,
                ``force_download``, as for ``ModelHubMixin.from_pretrained``.

        Raises:
            PretrainedError: a missing or incomplete folder, a repo that cannot be reached or is
                not a weaklfd model (one line).
        """
        name = str(pretrained_model_name_or_path)
        if not os.path.isdir(name):
            if os.path.exists(name):
                raise PretrainedError(f"{name} is a file, not an export folder (for a Lightning checkpoint use WeakLabelModel.from_checkpoint)")
            if not _HUB_ID.match(name):
                raise PretrainedError(f"no export folder {name}, and it is not a Hub repo id (user/name)")
        elif not (Path(name) / CONFIG_FILE).is_file():
            raise PretrainedError(f"{name} has no {CONFIG_FILE}: not a weaklfd export folder (make one with `weaklfd export`)")
        else:
            config = read_json_file(Path(name) / CONFIG_FILE, CONFIG_FILE)  # bounded, strict JSON, before the mixin parses it
            if not isinstance(config, dict) or config.get("format") != FORMAT:
                raise PretrainedError(f"{name} is not a weaklfd export ({CONFIG_FILE} has no format {FORMAT!r})")
        try:
            return super().from_pretrained(name, **kwargs)
        except (PretrainedError, WeakLFDError):
            raise
        except HFValidationError as err:
            raise PretrainedError(f"invalid Hub repo id {name!r}: {_one_line(err)}") from None
        except HfHubHTTPError as err:
            raise PretrainedError(f"the Hugging Face Hub has no weaklfd model {name!r}: {_one_line(err)}") from None
        except _transport_errors() as err:
            raise PretrainedError(f"cannot load {name!r} from the Hugging Face Hub: {_one_line(err)}") from None

    @classmethod
    def _from_pretrained(cls, *, model_id: str, revision, cache_dir, force_download, local_files_only, token, config=None, **model_kwargs):
        if os.path.isdir(model_id):
            weights = Path(model_id) / WEIGHTS_FILE
        else:
            weights = Path(hf_hub_download(
                repo_id=model_id, filename=WEIGHTS_FILE, revision=revision, cache_dir=cache_dir,
                force_download=force_download, token=token, local_files_only=local_files_only,
            ))
        if config is None:
            raise PretrainedError(f"{model_id} has no {CONFIG_FILE}: not a weaklfd export")
        return cls.from_files(config, weights, source=model_id)

    @classmethod
    def from_files(cls, config: dict, weights: str | Path, source: str = "") -> "WeakLabelModel":
        """Build the model from a parsed ``config.json`` and a ``model.safetensors`` file."""
        if not isinstance(config, dict) or config.get("format") != FORMAT:
            raise PretrainedError(f"{source or 'the config'} is not a weaklfd export (config.json has no format {FORMAT!r})")
        if not isinstance(config.get("format_version", 0), int) or isinstance(config.get("format_version"), bool):
            raise PretrainedError(f"{source}: config.json's format_version is {config.get('format_version')!r}, not an integer")
        if int(config.get("format_version", 0)) > FORMAT_VERSION:
            raise PretrainedError(f"{source} is export format {config['format_version']}; this weaklfd reads up to {FORMAT_VERSION}")
        if not Path(weights).is_file():
            raise PretrainedError(f"{source} has no {WEIGHTS_FILE}")
        check_file(weights, MAX_MODEL_BYTES, WEIGHTS_FILE)
        try:
            state = load_file(str(weights), device="cpu")
        except (SafetensorError, OSError, ValueError) as err:
            raise PretrainedError(f"{weights} is not a readable safetensors file ({' '.join(str(err).split())[:120]})") from None
        version = config.get("format_version")
        if version == 1:  # flat hyper-parameters and the training heads, from before the network was split out
            net = _network(model_config(config.get("hyper_parameters"), source or "the export"), network_state(state), source or "the export")
        else:
            model = config.get("model")
            if not isinstance(model, dict):
                raise PretrainedError(f"{source or 'the export'}: config.json has no model configuration")
            net = _network(_checked(lambda: ModelConfig.from_dict(model), source or "the export"), state, source or "the export")
        info = {k: v for k, v in config.items() if k not in ("hyper_parameters", "model")}
        return cls(net, info)

    @classmethod
    def from_checkpoint(cls, ckpt: str | Path | dict, info: dict | None = None, task: str | None = None) -> "WeakLabelModel":
        """A Lightning checkpoint as a WeakLabelModel.

        The checkpoint is read once, tensors only (:func:`weaklfd.checkpoint.read_checkpoint`,
        ``weights_only=True``), and the model is built from that same dict: nothing is unpickled
        beyond tensors, and the path is not opened a second time.

        Args:
            ckpt: a .ckpt path, or the dict ``read_checkpoint`` returned for it.
            info: metadata for ``config.json`` (see :func:`export_info`).
            task: when given, the task the checkpoint must have been trained on.
        """
        raw = ckpt if isinstance(ckpt, dict) else read_checkpoint(ckpt, task)
        where = f"checkpoint {ckpt}" if not isinstance(ckpt, dict) else "the checkpoint"
        hparams, state = raw["hyper_parameters"], raw["state_dict"]
        if is_flat(hparams):
            state = network_state(state)
        else:
            state = {k[4:]: v for k, v in state.items() if k.startswith("net.")}
        net = _network(model_config(hparams, where), state, where)
        return cls(net, {"variant": variant_name(hparams), **(info or {})})


def load_model(source: str | Path, task: str | None = None) -> WeakLabelModel:
    """The one way to a model: a Lightning checkpoint (.ckpt, read once, tensors only), an export folder or a
    Hub repo id; ``task``, when given, is the task it must have been trained on."""
    if (os.path.exists(str(source)) and not os.path.isdir(str(source))) or str(source).endswith(".ckpt"):
        model = WeakLabelModel.from_checkpoint(source, task=task)
    else:
        model = WeakLabelModel.from_pretrained(source)
    if task is not None and model.task != task:
        raise PretrainedError(f"model {source} is a {model.task} model, not {task}")
    return model


# ------------------------------------------------------------------------------------- export
def export_info(ckpt: str | Path, raw: dict | None = None) -> tuple[dict, Path | None]:
    """Provenance of a checkpoint for ``config.json`` (sha256, epoch, step, recipe, data card), and
    the resolved recipe (``config.yaml`` of its run folder) if there is one."""
    ckpt = Path(ckpt)
    raw = read_checkpoint(ckpt) if raw is None else raw
    run_dir = ckpt.resolve().parent.parent  # runs/<recipe>/<version>/checkpoints/x.ckpt
    recipe_name = None
    resolved = run_dir / "config.yaml"
    if resolved.is_file():
        try:
            cfg = yaml.safe_load(resolved.read_text(encoding="utf-8")) or {}
            recipe_name = ((cfg.get("trainer") or {}).get("logger") or {}).get("init_args", {}).get("name")
        except yaml.YAMLError:
            cfg = None
    return {
        "variant": variant_name(raw["hyper_parameters"]),
        "source": {
            "checkpoint": ckpt.name,
            "checkpoint_sha256": sha256_file(ckpt),
            "epoch": raw.get("epoch"),
            "global_step": raw.get("global_step"),
            "recipe": recipe_name,
            "lightning_version": raw.get("pytorch-lightning_version"),
        },
        "data": _data_record(raw.get("datamodule_hyper_parameters")),
    }, (resolved if resolved.is_file() else None)


def scene_images(data: str | Path, task: str, split: str = "test") -> list[tuple[int, np.ndarray]]:
    """(scene_id, (128, 128, 3) uint8 RGB) of each distinct scene of a dataset folder's split."""
    validate_dataset_dir(data, task)
    datasets.disable_progress_bars()
    rows = load_local(data, task, split=split).with_format("numpy")
    out, seen = [], set()
    for scene_id, image in zip(rows["scene_id"], rows["image"]):
        if int(scene_id) not in seen:
            seen.add(int(scene_id))
            out.append((int(scene_id), np.ascontiguousarray(image)))
    return out


def label_agreement(a: WeakLabelModel, b: WeakLabelModel, scenes: list[np.ndarray], num: int = 20, seed: int = 0) -> dict:
    """How often two models (e.g. float32 and float16 exports) generate the same heuristic labels.

    For every scene and every single label, both models draw ``num`` trajectories with the same
    seed; each trajectory's heuristic class of every group is compared.

    Returns:
        ``agreement`` (fraction of equal heuristic classes), ``trajectories`` compared,
        ``max_abs_position_rad`` and ``max_abs_effort_nm`` (largest differences of the outputs).
    """
    same = total = 0
    max_pos = max_eff = 0.0
    for k, image in enumerate(scenes):
        for group in a.schema.groups:
            for label in group.labels:
                s = seed + 1000 * k + 10 * a.schema.groups.index(group) + group.labels.index(label)
                out_a = a.generate(image, {group.name: label}, num, s)
                out_b = b.generate(image, {group.name: label}, num, s)
                ca, cb = out_a.heuristic_classes(), out_b.heuristic_classes()
                same += int((ca == cb).sum())
                total += ca.size
                max_pos = max(max_pos, float(np.abs(out_a.positions - out_b.positions).max()))
                max_eff = max(max_eff, float(np.abs(out_a.efforts - out_b.efforts).max()))
    return {
        "agreement": same / total if total else None,
        "classes_compared": total,
        "trajectories": num * len(scenes) * len(a.schema.labels),
        "num": num,
        "scenes": len(scenes),
        "seed": seed,
        "max_abs_position_rad": max_pos,
        "max_abs_effort_nm": max_eff,
    }


EXPORT_FILES = (CONFIG_FILE, WEIGHTS_FILE, RECIPE_FILE, "README.md", ".gitattributes")


def _export_entry(relative: Path) -> bool:
    """Whether a path inside an export folder is one that ``weaklfd export`` (or ``card``) writes."""
    parts = relative.parts
    if parts[0] == EXAMPLES_DIR:
        return len(parts) == 1 or (len(parts) == 2 and parts[1].endswith(".png"))
    return len(parts) == 1 and parts[0] in EXPORT_FILES


def _check_export_target(out_dir: Path, overwrite: bool) -> None:
    """PretrainedError when ``out_dir`` may not be (re)placed by an export: it exists without
    ``overwrite``, is not an export folder, or holds files an export does not write."""
    check_replaceable(out_dir, overwrite, f"a weaklfd export folder (no {CONFIG_FILE} of format {FORMAT!r})", _is_export,
                      _export_entry, "export", PretrainedError)


def _is_export(folder: Path) -> bool:
    """Whether ``folder`` holds an export's ``config.json`` (strict JSON of the export format)."""
    try:
        config = read_json_file(folder / CONFIG_FILE, CONFIG_FILE)
    except WeakLFDError:
        return False
    return isinstance(config, dict) and config.get("format") == FORMAT


def _write_export(model: "WeakLabelModel", stage: Path, dtype: str, recipe: Path | None, scenes: list, check_num: int,
                  min_agreement: float) -> dict[str, Any]:
    """Write the export's files into the staging folder ``stage``; the float16 check on what was written."""
    if recipe is not None:
        shutil.copyfile(recipe, stage / RECIPE_FILE)
    for scene_id, image in scenes:
        (stage / EXAMPLES_DIR).mkdir(exist_ok=True)
        if not cv2.imwrite(str(stage / EXAMPLES_DIR / f"{model.task}-scene-{scene_id}.png"), cv2.cvtColor(image, cv2.COLOR_RGB2BGR)):
            raise OSError(errno.EIO, "an example scene could not be written")
    result: dict[str, Any] = {"dtype": dtype}
    if dtype == "float16":
        model._save_dtype = "float16"
        model._save_pretrained(stage)  # weights and config first, then the check on what was written
        del model._save_dtype
        half = WeakLabelModel.from_pretrained(stage)
        check = label_agreement(model, half, [im for _, im in scenes], num=check_num)
        result["check"] = check
        if check["agreement"] is None or check["agreement"] < min_agreement:
            raise PretrainedError(
                f"the float16 export generates other heuristic labels than the checkpoint in "
                f"{1 - (check['agreement'] or 0):.2%} of {check['classes_compared']} cases (allowed: {1 - min_agreement:.2%}); export float32"
            )
        model.info["float16_check"] = check
    model._save_dtype = dtype
    model._save_pretrained(stage)
    del model._save_dtype
    WeakLabelModel.from_pretrained(stage)  # what was written loads
    _default_mode(stage)
    return result


def export_checkpoint(
    ckpt: str | Path,
    out_dir: str | Path,
    dtype: str = "float32",
    data: str | Path | None = None,
    check_num: int = 20,
    min_agreement: float = 0.99,
    overwrite: bool = False,
    finish: Callable[[Path], Any] | None = None,
) -> dict:
    """Export a Lightning checkpoint as safetensors + JSON (``weaklfd export``).

    Everything is written to a staging folder first and moved into place at the end, so a failure
    leaves nothing half-written.

    Args:
        ckpt: a weaklfd checkpoint (.ckpt).
        out_dir: the export folder to create.
        dtype: ``float32`` or ``float16``. A float16 export is checked against the checkpoint on
            the test scenes of ``data`` and refused below ``min_agreement``.
        data: a dataset folder: its test scenes are copied to ``examples/`` and used for the check.
        check_num: trajectories per scene and label in the float16 check.
        min_agreement: least fraction of equal heuristic labels a float16 export must reach.
        overwrite: replace an existing ``out_dir`` (only an export folder holding nothing else).
        finish: called with the staging folder once the export is written and loads, before it replaces
            anything (``weaklfd export`` writes the model card there); what it raises leaves ``out_dir`` as it was.

    Returns:
        ``path``, ``bytes`` (weights file size), ``dtype`` and, for float16, ``check``.
    """
    if dtype not in DTYPES:
        raise PretrainedError(f"unknown dtype {dtype!r}; choose one of {', '.join(DTYPES)}")
    out_dir = Path(out_dir)
    check_count(check_num, "--check-num", MAX_GENERATE)
    min_agreement = check_fraction(min_agreement, "--min-agreement")
    _check_export_target(out_dir, overwrite)
    if dtype == "float16" and data is None:
        raise PretrainedError("a float16 export is checked on test scenes: give --data DATASET_FOLDER")

    raw = read_checkpoint(ckpt)  # the one read of the checkpoint's tensors that the export is made of
    info, recipe = export_info(ckpt, raw)
    model = WeakLabelModel.from_checkpoint(raw, info)
    if not model.net.has_label_gaussians:
        raise PretrainedError(f"{ckpt} has no label Gaussians (train at least one epoch): it could not generate from labels")
    scenes = scene_images(data, model.task) if data is not None else []
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    try:
        with staged_folder(out_dir, lambda target: _check_export_target(target, overwrite)) as stage:
            result = _write_export(model, stage, dtype, recipe, scenes, check_num, min_agreement)
            if finish is not None:
                result["finish"] = finish(stage)
    except OSError as err:  # a full disk, a read-only folder: nothing is left behind (staged_folder)
        raise PretrainedError(f"cannot write the export {out_dir}: {err.strerror or _one_line(err)}") from None
    result["path"] = out_dir
    result["bytes"] = (out_dir / WEIGHTS_FILE).stat().st_size
    result["total_bytes"] = sum(p.stat().st_size for p in out_dir.rglob("*") if p.is_file())
    return result
