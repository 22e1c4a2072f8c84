"""Files written before the network and its losses were split: their flat hyper-parameters and state keys.

Until then a checkpoint's hyper-parameters were the 41 flat arguments of one module (``alpha``, ``beta``,
``scene_weight``, ...) and its state held the network, the label heads, the scene head and the adversaries side
by side. :func:`upgrade_hparams` maps them onto ``network`` and ``losses``; one that used a term weaklfd no
longer has is refused with one line naming it.
"""

from __future__ import annotations

from weaklfd.errors import ConfigError

# the removed settings, at the value that left them off
REMOVED = {
    "image_code_noise": 0.0, "keypoint_weight": 0.0, "swap_weight": 0.0, "scene_shuffle_weight": 0.0,
    "scene_shuffle_pairing": "random", "scene_shuffle_spatial": "train", "scene_to_efforts": "decoder",
    "independence_groups": None, "independence_spatial": "train", "label_entropy_weight": 0.0, "effort_weight": 1.0,
}
DATA = ("task", "group_sizes", "group_axes", "trajectory_shape")
OPTIMISER = ("lr", "betas", "eps", "weight_decay", "discriminator_lr", "noise_seed")
MODULE_ARGUMENTS = {*DATA, "network", "losses", *OPTIMISER}  # what a checkpoint's hyper-parameters hold since the split
ARCHITECTURE = {"latent_dim": 8, "image_code_dim": 4, "trajectory_code_dim": 32, "image_encoder": "conv", "image_code_norm": False,
                "decoder_width": 20, "time_features": 0}
# flat loss setting -> its default in the flat module
LOSS_SETTINGS = {"alpha": 1.0, "beta": 0.1, "beta_unaligned": None, "gamma": 10.0, "scene_weight": 0.0, "position_adversary": 0.0,
                 "peak_weight": 0.0, "timing_weight": 0.0, "timing_temperature": 0.02, "independence_weight": 0.0,
                 "transport_weight": 0.0, "press_transport_weight": 0.0}
# flat state prefix -> where it lives now (None: dropped)
STATE_PREFIXES = {"regularizer.discriminator.": "losses.latent_regularization.discriminator.", "heads.": "losses.weak_labels.heads.",
                  "scene_head.": "losses.scene_landmarks.head.", "adversary.": "losses.position_adversary.adversary."}
TRAINING_PREFIXES = tuple(STATE_PREFIXES)  # what an export of a flat model drops


def is_flat(hparams: dict) -> bool:
    """Whether hyper-parameters are the flat ones of a file written before the split."""
    return isinstance(hparams, dict) and "network" not in hparams and "losses" not in hparams and bool(
        set(hparams) & (set(LOSS_SETTINGS) | set(ARCHITECTURE) | set(REMOVED) | {"regularizer"}))


def _term(name: str, **init_args) -> dict:
    return {"class_path": f"weaklfd.losses.{name}", "init_args": init_args}


def upgrade_hparams(flat: dict, where: str = "the file") -> dict:
    """Flat hyper-parameters -> ``{task, group_sizes, group_axes, trajectory_shape, network, losses, lr, ...}``."""
    known = set(REMOVED) | set(DATA) | set(OPTIMISER) | set(ARCHITECTURE) | set(LOSS_SETTINGS) | {"regularizer"}
    flat = {k: v for k, v in flat.items() if not str(k).startswith("_")}  # LightningCLI's bookkeeping
    unknown = sorted(set(flat) - known)
    if unknown:
        raise ConfigError(f"{where} has a hyper-parameter weaklfd does not know: {unknown[0]!r}")
    for key, off in REMOVED.items():
        if key in flat and flat[key] != off:
            raise ConfigError(f"{where} was trained with {key}={flat[key]!r}, a setting weaklfd no longer has (an experiment "
                              "that lost): it cannot be loaded by this version")
    w = {k: flat.get(k, default) for k, default in LOSS_SETTINGS.items()}
    regularizer = dict(flat.get("regularizer") or {"class_path": "weaklfd.nn.GaussianKL"})
    init_args = dict(regularizer.get("init_args") or {})
    hidden = init_args.pop("hidden", (64, 64))  # the AAE discriminator's, now the regulariser loss's
    network = {**ARCHITECTURE, **{k: flat[k] for k in ARCHITECTURE if k in flat},
               "regularizer": {"class_path": regularizer.get("class_path"), "init_args": init_args}}
    losses = [_term("Reconstruction", weight=w["alpha"]),
              _term("LatentRegularization", weight=w["beta"], unaligned=w["beta_unaligned"], discriminator_hidden=list(hidden))]
    for key, name in (("gamma", "WeakLabels"), ("scene_weight", "SceneLandmarks"), ("position_adversary", "PositionAdversary"),
                      ("peak_weight", "Extremes")):
        if w[key] > 0:
            losses.append(_term(name, weight=w[key]))
    if w["timing_weight"] > 0:
        losses.append(_term("Timing", weight=w["timing_weight"], temperature=w["timing_temperature"]))
    for key, name in (("independence_weight", "Independence"), ("transport_weight", "Transport"), ("press_transport_weight", "PressTransport")):
        if w[key] > 0:
            losses.append(_term(name, weight=w[key]))
    return {**{k: flat[k] for k in DATA + OPTIMISER if k in flat}, "network": network, "losses": losses}


def upgrade_state(state: dict, flat: dict) -> dict:
    """A flat module's state dict -> the module's (``net.*`` and ``losses.<term>.*``); the label heads of a model
    trained without weak labels (gamma 0) are dropped, as it has no such term now."""
    out = {}
    for key, value in state.items():
        prefix = next((p for p in STATE_PREFIXES if key.startswith(p)), None)
        if prefix is None:
            out[f"net.{key}"] = value
        elif not (prefix == "heads." and float(flat.get("gamma", LOSS_SETTINGS["gamma"])) <= 0):
            out[STATE_PREFIXES[prefix] + key[len(prefix):]] = value
    return out


def network_state(state: dict) -> dict:
    """A flat module's state dict -> the network's (what an export holds): the training-only heads dropped."""
    return {k: v for k, v in state.items() if not k.startswith(TRAINING_PREFIXES)}
