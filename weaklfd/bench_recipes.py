"""``bench_recipes``: two recipes' training steps side by side in one process (``weaklfd bench recipes``).

The steps (batch, loss, backward, Adam) of recipe a and recipe b interleave after warm-up, one torch thread; per
step the CPU time, medians over the steps; the ratio a / b; recipe a's step by loss term (each term's forward, and
the step without it); the per-epoch extras (validation, label Gaussians, the image-code refresh); and the
estimated whole-fit ratio. docs/benchmarks.md has the figures.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import torch
import yaml

from datamodules import WeakLabelDataModule
from weaklfd.bench import BenchError
from weaklfd.callbacks import LabelGaussianCallback
from weaklfd.module import WeakLabelModule

def _recipe_module(recipe: str, data: str) -> tuple:
    """A recipe's module (seed 0) and its fitted DataModule (the recipe's ``data:`` section, ``path`` = ``data``)."""
    if not Path(recipe).is_file():
        raise BenchError(f"no recipe at {recipe} (run from the repository root)")
    spec = yaml.safe_load(Path(recipe).read_text(encoding="utf-8")) or {}
    dm = WeakLabelDataModule(**{**(spec.get("data") or {}), "path": data})
    dm.prepare_data()
    dm.setup("fit")
    torch.manual_seed(0)
    module = WeakLabelModule(task=dm.hparams.task, group_sizes=dm.group_sizes, group_axes=dm.group_axes, **(spec.get("model") or {}))
    module.net.channel_min.copy_(dm.normalizer.minimum)
    module.net.channel_max.copy_(dm.normalizer.maximum)
    return module, dm


class _Stepper:
    """One recipe's plain training loop, a step at a time (the next batch, ``_losses``, backward, Adam), over its
    train loader restarted when it runs out; each step's CPU (main thread) and wall seconds."""

    def __init__(self, module, dm):
        self.module, self.dm = module, dm
        opt = module.configure_optimizers()
        self.optimizer = opt[0] if isinstance(opt, tuple) else opt
        self.loader, self.k = iter(dm.train_dataloader()), 0
        module.train()

    def batch(self) -> dict:
        try:
            return next(self.loader)
        except StopIteration:
            self.loader = iter(self.dm.train_dataloader())
            return next(self.loader)

    def step(self) -> tuple[float, float]:
        t0, w0 = time.thread_time(), time.perf_counter()
        batch = self.batch()  # the batch too: the default recipe's pan rotation warps images as they are loaded
        loss = self.module._losses(batch, "train", self.k)[0]
        self.optimizer.zero_grad()
        loss.backward()
        self.optimizer.step()
        self.k += 1
        return time.thread_time() - t0, time.perf_counter() - w0


def _term_breakdown(module, batches: list[dict], repeats: int) -> dict:
    """Per extra loss term of ``module``: its forward's CPU seconds (timed around the term's call) and the step's
    forward + backward CPU seconds without it (the term's total share is the full step's minus that). Over the fixed
    ``batches``, ``repeats`` times, every variant of the step run on each batch in turn (the order rotating) so that
    other work on the machine hits them alike; medians over the steps. No optimiser step: the weights stay put."""
    paper = ("reconstruction", "latent_regularization", "weak_labels")
    extra = [k for k in module.losses if k not in paper]
    # the two transport terms share one decode: removing one alone moves its cost to the other
    ablations = {"(full step)": ()} | {k: (k,) for k in extra}
    if {"transport", "press_transport"} <= set(extra):
        ablations["transport + press_transport"] = ("transport", "press_transport")
    ablations["(all extra terms)"] = tuple(extra)
    terms = dict(module.losses.items())
    variants = {name: torch.nn.ModuleDict({k: t for k, t in terms.items() if k not in drop}) for name, drop in ablations.items()}
    forward = {k: [] for k in terms}
    total = {k: [] for k in ablations}
    clock, spent = time.thread_time, {}
    for key, term in terms.items():  # time each term's forward by wrapping it
        def timed(step, key=key, inner=term.forward):
            t0 = clock()
            out = inner(step)
            spent[key] = clock() - t0
            return out
        term.forward = timed
    names = list(ablations)
    try:
        for r in range(repeats):
            for k, batch in enumerate(batches):
                shift = (r * len(batches) + k) % len(names)
                for name in names[shift:] + names[:shift]:
                    module.losses = variants[name]
                    spent.clear()
                    t0 = clock()
                    loss = module._losses(batch, "train", k)[0]
                    module.zero_grad(set_to_none=True)
                    loss.backward()
                    total[name].append(clock() - t0)
                    if name == "(full step)":
                        for key in terms:
                            forward[key].append(spent.get(key, 0.0))
    finally:
        module.losses = torch.nn.ModuleDict(terms)
        for term in terms.values():
            del term.forward
    med = {k: statistics.median(v) for k, v in total.items()}
    full = med["(full step)"]
    return {"full_s": full, "forward_s": {k: statistics.median(v) for k, v in forward.items()}, "without_s": med,
            "share_s": {k: full - v for k, v in med.items() if k != "(full step)"}}


def _epoch_extras(module, dm, repeats: int) -> dict:
    """CPU seconds of what a fit does once per epoch besides its training steps: the image-code statistics refresh
    (``image_code_norm`` only), the label-Gaussian fit (the shared trainer's 10 samples) and the validation pass;
    the median of ``repeats`` after one untimed run."""
    from weaklfd.schema import LABELS

    clock = time.thread_time
    callback = LabelGaussianCallback(samples=10)

    def refresh():
        module.net.refresh_image_code_statistics(dm.train_set)

    def gaussians():
        callback.fit(module, dm.train_set)

    def validate():
        module.eval()
        with torch.no_grad():
            for k, batch in enumerate(dm.val_dataloader()):
                module._accumulate(module._losses(batch, "val", k)[1], len(batch[LABELS]))
        module._epoch_sums.clear()
        module.train()

    works = {"validation": validate, "label_gaussians": gaussians}
    if module.net.config.image_code_norm:
        works["image_code_refresh"] = refresh
    out = {}
    for name, work in works.items():
        work()  # once untimed: what a fit does from its second epoch on (kept images, fitted statistics)
        runs = []
        for _ in range(repeats):
            t0 = clock()
            work()
            runs.append(clock() - t0)
        out[name] = statistics.median(runs)
    return out


def bench_recipes(
    a: str = "recipes/vae_weak.yaml", b: str = "recipes/paper/vae_weak.yaml", data: str = "weak-label-lfd",
    steps: int = 100, warmup: int = 120, breakdown_steps: int = 8, repeats: int = 4, epochs: int = 100,
) -> dict:
    """Training steps of recipes ``a`` and ``b`` side by side in one process, interleaved step by step (a, b, a,
    b, ...) after ``warmup`` steps of each (the default fills the Independence term's bank as an epoch does), their
    median CPU seconds per step and the ratio a/b; ``a``'s step broken down by loss term (:func:`_term_breakdown`
    over ``breakdown_steps`` fixed batches, ``repeats`` times); each recipe's per-epoch extras
    (:func:`_epoch_extras`); and the estimated whole-fit seconds ``epochs * (steps_per_epoch * step + extras)``.

    CPU time of the main thread (``time.thread_time``): with one torch thread the step runs there, and other
    processes on the machine inflate it less than wall time (reported too).
    """
    recipes = {"a": a, "b": b}
    built = {k: _recipe_module(path, data) for k, path in recipes.items()}
    steppers = {k: _Stepper(*v) for k, v in built.items()}
    for k in range(warmup):
        for s in steppers.values():
            s.step()
    cpu, wall = {k: [] for k in recipes}, {k: [] for k in recipes}
    for k in range(steps):
        for name, s in steppers.items() if k % 2 == 0 else reversed(steppers.items()):
            used, spent = s.step()
            cpu[name].append(used)
            wall[name].append(spent)
    step = {k: statistics.median(v) for k, v in cpu.items()}
    module_a, dm_a = built["a"]
    fixed = [steppers["a"].batch() for _ in range(breakdown_steps)]
    breakdown = _term_breakdown(module_a, fixed, repeats)
    extras = {k: _epoch_extras(*built[k], 3) for k in recipes}
    per_epoch = {k: len(built[k][1].train_dataloader()) for k in recipes}
    fit = {k: epochs * (per_epoch[k] * step[k] + sum(extras[k].values())) for k in recipes}
    return {"recipes": recipes, "step_cpu_s": step, "step_wall_s": {k: statistics.median(v) for k, v in wall.items()},
            "ratio": step["a"] / step["b"], "breakdown": breakdown, "extras_s": extras, "steps_per_epoch": per_epoch,
            "fit_s": fit, "fit_ratio": fit["a"] / fit["b"], "epochs": epochs, "steps": steps, "warmup": warmup,
            "threads": torch.get_num_threads()}
