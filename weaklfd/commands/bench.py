"""``weaklfd bench train|profile|eval|build``: the project's benchmarks.

    weaklfd bench train --data weak-label-lfd --steps 60 --repeats 5
    weaklfd bench profile --steps 40                 # where a training step's time goes
    weaklfd bench speedups --recipe recipes/paper/vae_weak.yaml   # fused Adam + channels-last vs before
    weaklfd bench eval --num 1000                    # the 50,000-trajectory single-label protocol, FK throughput
    weaklfd bench build --repeats 3
"""

from __future__ import annotations

import argparse

from rich.console import Console


def add_parser(verbs: argparse._SubParsersAction) -> None:
    p = verbs.add_parser("bench", help="benchmarks: training step overhead, dataset build time")
    which = p.add_subparsers(dest="bench", metavar="BENCH", required=True)
    t = which.add_parser("train", help="Lightning fit vs a plain PyTorch loop, milliseconds per step")
    t.add_argument("--data", default="weak-label-lfd", help="dataset folder (built if missing)")
    t.add_argument("--task", default="dabbing", choices=("dabbing", "pouring"))
    t.add_argument("--steps", type=int, default=60, help="timed steps per run")
    t.add_argument("--warmup", type=int, default=10, help="untimed steps first")
    t.add_argument("--repeats", type=int, default=5, help="interleaved runs of each")
    t.set_defaults(run=_train)
    pr = which.add_parser("profile", help="where a plain training step's time goes (ms per step)")
    pr.add_argument("--data", default="weak-label-lfd", help="dataset folder (built if missing)")
    pr.add_argument("--task", default="dabbing", choices=("dabbing", "pouring"))
    pr.add_argument("--steps", type=int, default=40, help="profiled steps")
    pr.set_defaults(run=_profile)
    sp = which.add_parser("speedups", help="fit steps before and after the speed-ups (fused Adam, channels-last convolutions)")
    sp.add_argument("--data", default="weak-label-lfd", help="dataset folder (built if missing)")
    sp.add_argument("--task", default="dabbing", choices=("dabbing", "pouring"))
    sp.add_argument("--recipe", default=None, help="a recipe whose model to time (default: the paper's VAE-weak)")
    sp.add_argument("--steps", type=int, default=100, help="timed steps per run")
    sp.add_argument("--warmup", type=int, default=10, help="untimed steps first")
    sp.add_argument("--repeats", type=int, default=5, help="interleaved runs of each")
    sp.set_defaults(run=_speedups)
    e = which.add_parser("eval", help="seconds of the full single-label protocol; FK throughput vs pytorch-kinematics")
    e.add_argument("--data", default="weak-label-lfd", help="dataset folder")
    e.add_argument("--ckpt", default=None, help="a dabbing checkpoint (default: a fresh model; the cost does not depend on weights)")
    e.add_argument("--num", type=int, default=1000, help="samples per test scene and label (paper: 1000)")
    e.set_defaults(run=_eval)
    b = which.add_parser("build", help="seconds to build both datasets")
    b.add_argument("--repeats", type=int, default=3)
    b.set_defaults(run=_build)


def _train(args: argparse.Namespace) -> int:
    from weaklfd.bench import bench_train

    r = bench_train(args.data, args.task, args.steps, args.warmup, args.repeats)
    console = Console()
    console.print(f"steps per run {r['steps']}, repeats {r['repeats']}, torch threads {r['threads']}")
    for name in ("lightning", "plain"):
        runs = ", ".join(f"{1000 * t:.1f}" for t in r["runs"][name])
        console.print(f"{name:9s} median {1000 * r[name + '_s']:.2f} ms/step  (runs: {runs})")
    console.print(f"ratio lightning / plain: {r['ratio']:.3f}")
    # process CPU time: what each loop costs, not inflated by other processes on a shared machine
    for name in ("lightning", "plain"):
        runs = ", ".join(f"{1000 * t:.1f}" for t in r["cpu_runs"][name])
        console.print(f"{name:9s} median {1000 * r['cpu_' + name + '_s']:.2f} ms CPU/step  (runs: {runs})")
    console.print(f"CPU-time ratio lightning / plain: {r['cpu_ratio']:.3f}")
    return 0


def _build(args: argparse.Namespace) -> int:
    from weaklfd.bench import bench_build

    r = bench_build(args.repeats)
    runs = ", ".join(f"{t:.1f}" for t in r["runs"])
    Console().print(f"build both datasets: median {r['median_s']:.1f} s  (runs: {runs})")
    return 0


def _speedups(args: argparse.Namespace) -> int:
    from weaklfd.bench import bench_speedups

    r = bench_speedups(args.data, args.task, args.steps, args.warmup, args.repeats, args.recipe)
    console = Console()
    console.print(f"{r['recipe']}: Lightning fit, {r['steps']} steps per run, {r['repeats']} interleaved repeats, torch threads {r['threads']}")
    for name, what in (("reference", "reference (Adam loop, NCHW convs)"), ("project", "project (fused Adam, channels-last)")):
        runs = ", ".join(f"{1000 * t:.1f}" for t in r["cpu_runs"][name])
        console.print(f"{what:36s} median {1000 * r['cpu_s'][name]:.2f} ms CPU/step, wall {1000 * r['wall_s'][name]:.2f}  (CPU runs: {runs})")
    console.print(f"ratio project / reference (CPU): {r['ratio']:.3f}; losses agree to {r['loss_max_rel_diff']:.1e} (max relative difference over a run)")
    return 0


def _profile(args: argparse.Namespace) -> int:
    from weaklfd.bench import profile_train_step

    r = profile_train_step(args.data, args.task, args.steps)
    console = Console()
    per, fwd = r["per_step"], r["forward"]
    console.print(f"training step, batch 8, {r['steps']} steps, torch threads {r['threads']}: {1000 * per['step']:.1f} ms CPU per step")
    for name in ("data", "losses", "backward", "optimizer"):
        console.print(f"  {name:10s} {1000 * per[name]:7.2f} ms")
        if name == "losses":
            for part, t in fwd.items():
                console.print(f"    forward {part:19s} {1000 * t:7.2f} ms   ({r['parameters'][part]:,} parameters)")
            console.print(f"    loss terms, noise, accuracy {1000 * per['forward_other']:7.2f} ms")
    console.print("top operators by self CPU time (forward and backward), ms per step, calls per step:")
    for key, ms, calls in r["ops"]:
        console.print(f"  {key:40s} {ms:7.2f}  x{calls}")
    return 0


def _eval(args: argparse.Namespace) -> int:
    from weaklfd.bench import bench_eval
    from weaklfd.errors import WeakLFDError

    if args.num < 1:
        raise WeakLFDError(f"--num must be a positive integer, got {args.num}")
    r = bench_eval(args.data, args.ckpt, args.num)
    console = Console()
    console.print(f"single-label protocol: {r['scenes']} scenes x {r['num']} samples x 10 labels = {r['trajectories']:,} "
                  f"trajectories generated and judged in {r['seconds']:.1f} s (torch threads {r['threads']})")
    fk = r["fk_poses_per_s"]
    console.print(f"tool FK on {r['fk_poses']:,} generated poses: weaklfd {fk['weaklfd'] / 1e6:.2f} M poses/s, "
                  f"pytorch-kinematics forward_kinematics {fk['pytorch_kinematics'] / 1e6:.2f} M poses/s "
                  f"(x{fk['weaklfd'] / fk['pytorch_kinematics']:.1f}; max |difference| {r['fk_max_abs_diff']:.1e})")
    return 0
