"""Benchmarks the project ships (the project's performance figures come from here, not from timed tests).

- ``bench_train``: per-step time of Lightning's fit against a plain PyTorch loop over the same
  model, batches and optimiser, interleaved in one process; medians over repeats.
- ``bench_speedups``: Lightning fit steps of the reference layout (Adam's per-tensor loop,
  contiguous image convolutions) against the project's (fused Adam, channels-last convolutions),
  interleaved, with the losses of both checked to agree step by step.
- ``bench_build``: seconds to simulate and write both datasets.
- ``bench_load``: a short fit and the single-label protocol alone and beside a two-thread CPU load,
  with the project's thread policy (:mod:`weaklfd.threads`) and with torch's and OpenMP's defaults.
"""

from __future__ import annotations

import copy
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import lightning as L
import torch
import yaml
from torch.profiler import ProfilerActivity, profile

from datamodules import WeakLabelDataModule
from datamodules.build import build_dataset
from weaklfd.callbacks import LabelGaussianCallback
from weaklfd.errors import WeakLFDError
from weaklfd.evaluation import held_out_scenes, load_demos, make_labeler, single_label_scores
from weaklfd.module import WeakLabelModule
from weaklfd.pretrained import load_model
from weaklfd.robot.fast_fk import SerialArmKinematics
from weaklfd.robot.kinematics import PR2Arm
from weaklfd.threads import SETTING, THREAD_VARIABLES, available_cpus, thread_env


class _StepTimer(L.Callback):
    """Wall and process CPU time from the start of batch ``warmup`` to the end of the last batch."""

    def __init__(self, warmup: int):
        self.warmup, self.start, self.end, self.cpu_start, self.cpu_end = warmup, None, None, None, None

    def on_train_batch_start(self, trainer, module, batch, batch_idx):
        if batch_idx == self.warmup:
            self.start, self.cpu_start = time.perf_counter(), time.process_time()

    def on_train_batch_end(self, trainer, module, outputs, batch, batch_idx):
        self.end, self.cpu_end = time.perf_counter(), time.process_time()


def _lightning_steps(module, loader, steps: int, warmup: int) -> tuple[float, float]:
    """(wall, CPU) seconds per step of Lightning fit."""
    used, spent, _ = _fit_steps(module, loader, steps, warmup)
    return spent, used


def _plain_steps(module, loader, steps: int, warmup: int) -> float:
    optimizer = module.configure_optimizers()
    optimizer = optimizer[0] if isinstance(optimizer, tuple) else optimizer
    module.train()
    start = cpu_start = None
    for k, batch in enumerate(loader):
        if k == warmup:
            start, cpu_start = time.perf_counter(), time.process_time()
        if k == warmup + steps:
            break
        loss = module._losses(batch, "train", k)[0]
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    return (time.perf_counter() - start) / steps, (time.process_time() - cpu_start) / steps


def _module_and_loader(data: str, task: str, batches: int = 0, **model):
    """A freshly initialised model (seed 0; ``model``: its arguments, default the paper's VAE-weak)
    and the fitted DataModule; ValueError if the train loader has fewer than ``batches`` batches."""
    dm = WeakLabelDataModule(path=data, task=task)
    dm.prepare_data()
    dm.setup("fit")
    if len(dm.train_dataloader()) < batches:
        raise ValueError(f"the train loader has {len(dm.train_dataloader())} batches; ask for fewer steps")
    torch.manual_seed(0)
    return WeakLabelModule(task=task, group_sizes=dm.group_sizes, group_axes=dm.group_axes, **model), dm


def bench_train(data: str = "weak-label-lfd", task: str = "dabbing", steps: int = 60, warmup: int = 10, repeats: int = 5) -> dict:
    """Median seconds per training step: Lightning fit and the plain loop, and their ratio.

    Both run the VAE-weak model from the same initial weights, with the same DataLoader (batch 8,
    augmented samples) and the same Adam optimiser; the two are interleaved repeat by repeat so
    that load on the machine hits both alike.
    """
    base, dm = _module_and_loader(data, task, warmup + steps)
    times = {"lightning": [], "plain": []}
    cpu = {"lightning": [], "plain": []}
    for _ in range(repeats):
        for name, loop in (("lightning", _lightning_steps), ("plain", _plain_steps)):
            wall, used = loop(copy.deepcopy(base), dm.train_dataloader(), steps, warmup)
            times[name].append(wall)
            cpu[name].append(used)
    lightning, plain = statistics.median(times["lightning"]), statistics.median(times["plain"])
    cpu_l, cpu_p = statistics.median(cpu["lightning"]), statistics.median(cpu["plain"])
    return {"lightning_s": lightning, "plain_s": plain, "ratio": lightning / plain, "runs": times,
            "cpu_lightning_s": cpu_l, "cpu_plain_s": cpu_p, "cpu_ratio": cpu_l / cpu_p, "cpu_runs": cpu,
            "steps": steps, "repeats": repeats, "threads": torch.get_num_threads()}


class _LossRecorder(L.Callback):
    def __init__(self):
        self.losses = []

    def on_train_batch_end(self, trainer, module, outputs, batch, batch_idx):
        loss = outputs["loss"] if isinstance(outputs, dict) else outputs
        self.losses.append(float(loss))


def reference_layout(module):
    """``module`` as the project ran before its speed-ups: Adam's per-parameter loop (not fused) and
    the image convolutions in contiguous (NCHW) memory. In place; returns the module."""
    encoder = module.net.image_encoder
    if hasattr(encoder, "memory_format"):
        encoder.memory_format = torch.contiguous_format  # instance attribute: this module only
        encoder.convs.to(memory_format=torch.contiguous_format)
    configure = module.configure_optimizers

    def unfused():
        opts = configure()
        for opt in opts if isinstance(opts, tuple) else (opts,):
            for group in opt.param_groups:
                group["fused"] = False
        return opts

    module.configure_optimizers = unfused
    return module


def _fit_steps(module, loader, steps: int, warmup: int) -> tuple[float, float, list[float]]:
    """(CPU, wall) seconds per step of Lightning fit after ``warmup`` steps, and every step's loss."""
    timer, losses = _StepTimer(warmup), _LossRecorder()
    trainer = L.Trainer(
        max_steps=warmup + steps, limit_val_batches=0, num_sanity_val_steps=0, logger=False,
        enable_checkpointing=False, enable_progress_bar=False, enable_model_summary=False,
        accelerator="cpu", devices=1, callbacks=[timer, losses], deterministic=True,
    )
    trainer.fit(module, train_dataloaders=loader)
    return (timer.cpu_end - timer.cpu_start) / steps, (timer.end - timer.start) / steps, losses.losses


def bench_speedups(
    data: str = "weak-label-lfd", task: str = "dabbing", steps: int = 100, warmup: int = 10, repeats: int = 5,
    recipe: str | None = None,
) -> dict:
    """Per-step CPU time of Lightning fit, reference layout vs the project's, interleaved repeat by repeat.

    Both start from the same weights (the recipe's model, or the default VAE-weak) and see the same
    batches; the losses of every step are compared (they differ only by floating-point rounding).
    CPU time of the process (``time.process_time``), which other jobs on a shared machine inflate
    less than wall time; wall time is reported too.
    """
    kwargs = {}
    if recipe is not None:  # its model: section (the regulariser as its class_path dict, which the module takes)

        kwargs = dict((yaml.safe_load(Path(recipe).read_text(encoding="utf-8")) or {}).get("model") or {})
    base, dm = _module_and_loader(data, task, warmup + steps, **kwargs)
    cpu, wall, losses = {"reference": [], "project": []}, {"reference": [], "project": []}, {}
    for _ in range(repeats):
        for name in ("reference", "project"):
            module = copy.deepcopy(base)
            if name == "reference":
                reference_layout(module)
            used, spent, seen = _fit_steps(module, dm.train_dataloader(), steps, warmup)
            cpu[name].append(used)
            wall[name].append(spent)
            losses[name] = seen
    ref, new = losses["reference"], losses["project"]
    rel = max(abs(a - b) / max(abs(a), 1e-12) for a, b in zip(ref, new))
    med = {k: statistics.median(v) for k, v in cpu.items()}
    return {"cpu_s": med, "cpu_runs": cpu, "wall_s": {k: statistics.median(v) for k, v in wall.items()}, "wall_runs": wall,
            "ratio": med["project"] / med["reference"], "loss_max_rel_diff": rel, "steps": steps, "repeats": repeats,
            "threads": torch.get_num_threads(), "recipe": recipe or "WeakLabelModule defaults (the paper's VAE-weak)"}


def bench_build(repeats: int = 3, seed: int = 0) -> dict:
    """Median seconds of ``build_dataset`` for both tasks (simulate, render, validate, write)."""
    runs = []
    for k in range(repeats):
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            build_dataset(Path(tmp) / "weak-label-lfd", seed=seed, progress=False)
            runs.append(time.perf_counter() - start)
    return {"median_s": statistics.median(runs), "runs": runs, "repeats": repeats}


def profile_train_step(data: str = "weak-label-lfd", task: str = "dabbing", steps: int = 40, warmup: int = 5, top: int = 12) -> dict:
    """Where a plain training step's time goes (one process, the current torch threads).

    Wall time per step is split into: the DataLoader's next batch; the forward pass of each
    submodule (image encoder, trajectory encoder with its 4800-wide FC, posterior MLP, regulariser,
    decoder, label heads; timed by forward hooks); the loss and the rest of ``_losses`` (noise
    generator, label-accuracy update); backward; the optimiser step. torch.profiler's operator table
    (self CPU time, forward and backward ops) says which kernels dominate.

    Times are the main thread's CPU time (``time.thread_time``), which other processes on a shared
    machine do not inflate; with one torch thread all the step's work runs on that thread.
    """
    module, dm = _module_and_loader(data, task)
    optimizer = module.configure_optimizers()
    optimizer = optimizer[0] if isinstance(optimizer, tuple) else optimizer
    module.train()
    parts = ("image_encoder", "trajectory_encoder", "posterior_mlp", "regularizer", "decoder", "heads")
    clock = time.thread_time
    spent = {p: 0.0 for p in parts}
    started = {}
    handles = []
    owners = {"heads": module.weak_labels} if module.weak_labels is not None else {}
    for name in parts:
        sub = getattr(owners.get(name, module.net), name)
        handles.append(sub.register_forward_pre_hook(lambda m, a, name=name: started.__setitem__(name, clock())))
        handles.append(sub.register_forward_hook(lambda m, a, o, name=name: spent.__setitem__(name, spent[name] + clock() - started[name])))
    # the regulariser's sample() is not its forward: time it by wrapping the bound method
    sample = module.net.regularizer.sample

    def timed_sample(*args, **kwargs):
        t0 = clock()
        out = sample(*args, **kwargs)
        spent["regularizer"] += clock() - t0
        return out

    module.net.regularizer.sample = timed_sample
    totals = {"data": 0.0, "losses": 0.0, "backward": 0.0, "optimizer": 0.0, "step": 0.0}
    loader = iter(dm.train_dataloader())

    prof = profile(activities=[ProfilerActivity.CPU])
    for k in range(warmup + steps):
        if k == warmup:  # reset after warm-up
            spent.update({p: 0.0 for p in parts})
            totals.update({p: 0.0 for p in totals})
            prof.__enter__()
        t0 = clock()
        batch = next(loader)
        t1 = clock()
        loss = module._losses(batch, "train", k)[0]
        t2 = clock()
        optimizer.zero_grad()
        loss.backward()
        t3 = clock()
        optimizer.step()
        t4 = clock()
        for key, dt in (("data", t1 - t0), ("losses", t2 - t1), ("backward", t3 - t2), ("optimizer", t4 - t3), ("step", t4 - t0)):
            totals[key] += dt
    prof.__exit__(None, None, None)
    module.net.regularizer.sample = sample
    for h in handles:
        h.remove()
    per = {k: v / steps for k, v in totals.items()}
    forward = {p: spent[p] / steps for p in parts}
    per["forward_other"] = per["losses"] - sum(forward.values())  # loss terms, CE, noise generator, accuracy update
    ops = sorted(prof.key_averages(), key=lambda e: -e.self_cpu_time_total)[:top]
    table = [(e.key, e.self_cpu_time_total / 1e3 / steps, e.count // steps) for e in ops]  # ms per step, calls per step
    return {"per_step": per, "forward": forward, "ops": table, "steps": steps, "threads": torch.get_num_threads(),
            "parameters": {p: sum(x.numel() for x in getattr(owners.get(p, module.net), p).parameters()) for p in parts}}


def bench_eval(
    data: str = "weak-label-lfd", ckpt: str | None = None, num: int = 1000, seed: int = 0, fk_batch: int = 240_000
) -> dict:
    """The full single-label protocol timed: every test scene x ``num`` samples x every label generated
    and judged with forward kinematics and the heuristics (dabbing: 5 x 1000 x 10 = 50,000).

    Without ``ckpt`` a freshly initialised VAE-weak model with label Gaussians fitted on its (random)
    codes is used: the cost does not depend on the weights. Also times the project's tool FK against
    pytorch-kinematics' ``forward_kinematics`` on the same joint batch (``fk_batch`` poses).
    """
    module, labeler, scenes = _protocol(data, ckpt)
    schema = module.schema
    start = time.perf_counter()
    scores = single_label_scores(module, labeler, scenes, num, seed)
    seconds = time.perf_counter() - start
    trajectories = len(scenes) * num * len(schema.labels)

    # FK throughput on one batch of generated joint angles: ours vs pytorch-kinematics
    gen = module.generate(scenes[0].image, {0: 0}, max(1, fk_batch // schema_steps(module)), seed=seed)
    q = gen["positions"].double().reshape(-1, 7)[:fk_batch]
    arm, fast = PR2Arm(), SerialArmKinematics()
    timings = {}
    for name, fn in (("weaklfd", fast.tool_pose), ("pytorch_kinematics", lambda x: arm.chain.forward_kinematics(x).get_matrix())):
        runs = []
        for _ in range(3):
            t0 = time.perf_counter()
            fn(q)
            runs.append(time.perf_counter() - t0)
        timings[name] = len(q) / min(runs)
    agree = float((fast.tool_pose(q[:2000]) - arm.tool_pose(q[:2000])).abs().max())
    return {"seconds": seconds, "trajectories": trajectories, "scenes": len(scenes), "num": num,
            "mean_accuracy": sum(v["acc_mean"] for v in scores.values()) / len(scores),
            "fk_poses_per_s": timings, "fk_poses": len(q), "fk_max_abs_diff": agree, "threads": torch.get_num_threads()}


def _protocol(data: str, ckpt: str | None = None, fresh: tuple | None = None) -> tuple:
    """(network, labeler, held-out scenes) of the single-label protocol: ``ckpt``'s, or a fresh model's
    (``fresh``: a module and its fitted DataModule, default the VAE-weak) with label Gaussians fitted on its
    (random) codes."""
    if ckpt is None:
        trained, dm = fresh or _module_and_loader(data, "dabbing")
        trained.net.channel_min.copy_(dm.normalizer.minimum)
        trained.net.channel_max.copy_(dm.normalizer.maximum)
        LabelGaussianCallback(samples=2).fit(trained, dm.train_set)
        module = trained.net.eval()
    else:
        module = load_model(ckpt).net
    demos = load_demos(data, module.schema, "test", module.channel_min, module.channel_max)
    return module, make_labeler(module), held_out_scenes(demos, module.schema)


def schema_steps(module) -> int:
    return int(module.config.trajectory_shape[0])


# --- under load -------------------------------------------------------------------------------------

# the neighbour: another program's 2-thread torch matmul loop, with torch's and OpenMP's defaults
LOAD_SCRIPT = """
import torch
torch.set_num_threads({threads})
a = torch.randn(512, 512)
a @ a
print("ready", flush=True)
while True:
    a @ a
"""
MODES = ("weaklfd", "default")  # the project's thread policy; torch's and OpenMP's own (OMP_WAIT_POLICY unset)
WORKS = ("fit", "eval")


class BenchError(WeakLFDError, RuntimeError):
    """A benchmark's input is missing, or one of its child processes failed."""


def _untuned_env(environ=None) -> dict[str, str]:
    """``environ`` without any thread or wait-policy setting: what a program run without weaklfd's policy gets."""
    return {k: v for k, v in (os.environ if environ is None else environ).items()
            if k not in (*THREAD_VARIABLES, "OMP_WAIT_POLICY", SETTING)}


def mode_env(mode: str, threads: int | None = None) -> dict[str, str]:
    """The environment of a measured process: ``weaklfd`` the CLI's (``threads`` or the available cores,
    passive wait), ``default`` torch's and OpenMP's defaults (``WEAKLFD_THREADS=off``)."""
    if mode == "weaklfd":
        return thread_env(threads, _untuned_env())
    if mode == "default":
        return {**_untuned_env(), SETTING: "off"}
    raise ValueError(f"unknown mode {mode!r}; modes are: {', '.join(MODES)}")


class _Load:
    """A ``threads``-thread matmul loop in a child process while the ``with`` block runs (started and warm
    before it is entered)."""

    def __init__(self, threads: int):
        self.threads, self.process = threads, None

    def __enter__(self):
        self.process = subprocess.Popen([sys.executable, "-c", LOAD_SCRIPT.format(threads=self.threads)],
                                        env=_untuned_env(), stdout=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True)
        if self.process.stdout.readline().strip() != "ready":
            self.__exit__()
            raise BenchError("the CPU load process did not start")
        return self

    def __exit__(self, *exc):
        self.process.kill()
        self.process.wait()
        self.process.stdout.close()


def _timed(work) -> dict:
    wall, cpu = time.perf_counter(), time.process_time()
    work()
    return {"wall_s": time.perf_counter() - wall, "cpu_s": time.process_time() - cpu}


def load_probe(data: str, recipe: str, steps: int, warmup: int, num: int, load_threads: int = 2) -> dict:
    """One repeat, in this process (run by :func:`bench_load` in a child with the mode's environment):
    ``{work: {"alone"|"beside": {"wall_s", "cpu_s"}}}`` for ``fit`` (seconds per Lightning fit step of
    the recipe's model, after ``warmup`` steps) and ``eval`` (seconds of the single-label protocol with
    ``num`` samples per scene and label); each alone, then beside a ``load_threads``-thread matmul loop."""
    model = dict((yaml.safe_load(Path(recipe).read_text(encoding="utf-8")) or {}).get("model") or {})
    base, dm = _module_and_loader(data, "dabbing", warmup + steps, **model)
    network, labeler, scenes = _protocol(data, fresh=(copy.deepcopy(base), dm))

    def fit() -> dict:
        cpu, wall, _ = _fit_steps(copy.deepcopy(base), dm.train_dataloader(), steps, warmup)
        return {"wall_s": wall, "cpu_s": cpu}

    works = {"fit": fit, "eval": lambda: _timed(lambda: single_label_scores(network, labeler, scenes, num, 0))}
    out = {}
    for name, work in works.items():
        out[name] = {"alone": work()}
        with _Load(load_threads):
            out[name]["beside"] = work()
    return {"runs": out, "threads": torch.get_num_threads(), "interop_threads": torch.get_num_interop_threads(),
            "wait_policy": os.environ.get("OMP_WAIT_POLICY")}


def _child(mode: str, args: dict, threads: int | None) -> dict:
    """:func:`load_probe` in a fresh interpreter with ``mode``'s environment (libgomp reads the wait policy
    once, when torch loads it, so a mode cannot be switched inside one process)."""
    script = ("import json, sys\nfrom weaklfd.threads import configure\nconfigure()  # as the CLI's main() does\n"
              f"from weaklfd.bench import load_probe\nprint(json.dumps(load_probe(**{args!r})))\n")
    done = subprocess.run([sys.executable, "-c", script], env=mode_env(mode, threads), capture_output=True, text=True)
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise BenchError(f"the {mode} probe failed (exit {done.returncode}): {last}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def bench_load(
    data: str = "weak-label-lfd", recipe: str = "recipes/vae_weak.yaml", steps: int = 20, warmup: int = 5,
    num: int = 100, repeats: int = 3, modes: tuple[str, ...] = MODES, threads: int | None = None,
    load_threads: int = 2, report=None,
) -> dict:
    """Medians of a short fit and of the single-label protocol alone and beside a ``load_threads``-thread
    matmul loop, for each thread ``mode`` (:data:`MODES`), and the ratios beside / alone.

    Every repeat runs one child process per mode (the order of the modes alternating from repeat to
    repeat), each measuring fit alone, fit beside the load, eval alone, eval beside the load, so that
    other activity on the machine hits every case alike. ``cpu_per_wall`` alone shows the OpenMP
    threads' spinning: above 1 the pool's idle threads burn a core between kernels.
    """
    if not Path(recipe).is_file():
        raise BenchError(f"no recipe at {recipe} (run from the repository root or pass --recipe)")
    args = {"data": data, "recipe": recipe, "steps": steps, "warmup": warmup, "num": num, "load_threads": load_threads}
    runs = {m: [] for m in modes}
    for k in range(repeats):
        for mode in modes if k % 2 == 0 else modes[::-1]:
            runs[mode].append(_child(mode, args, threads))
            if report is not None:
                r = runs[mode][-1]["runs"]
                report(f"repeat {k + 1}/{repeats} {mode:8s} " + ", ".join(
                    f"{w} {r[w]['alone']['wall_s']:.3f} -> {r[w]['beside']['wall_s']:.3f} s" for w in WORKS))
    result = {"modes": {}, "settings": {**args, "repeats": repeats, "cores": available_cpus(), "threads": threads,
                                        "load": f"a {load_threads}-thread torch matmul loop (512 x 512, torch defaults)"}}
    for mode, probes in runs.items():
        summary = {"threads": probes[0]["threads"], "interop_threads": probes[0]["interop_threads"],
                   "wait_policy": probes[0]["wait_policy"], "runs": [p["runs"] for p in probes]}
        for work in WORKS:
            med = {c: {t: statistics.median(p["runs"][work][c][t] for p in probes) for t in ("wall_s", "cpu_s")}
                   for c in ("alone", "beside")}
            # each repeat's beside / alone: the two ran a minute apart, so other activity hit both alike
            paired = [p["runs"][work]["beside"]["wall_s"] / p["runs"][work]["alone"]["wall_s"] for p in probes]
            summary[work] = {**med, "ratio": med["beside"]["wall_s"] / med["alone"]["wall_s"], "ratios": paired,
                             "ratio_of_repeats": statistics.median(paired),
                             "cpu_per_wall_alone": med["alone"]["cpu_s"] / med["alone"]["wall_s"]}
        result["modes"][mode] = summary
    return result
