"""``weaklfd bench train|profile|speedups|recipes|eval|build|load``: the project's benchmarks.

    weaklfd bench train --data weak-label-lfd --steps 60 --repeats 5
    weaklfd bench profile --steps 40                 # where a training step's time goes
    weaklfd bench speedups --recipe recipes/paper/vae_weak.yaml   # fused Adam + channels-last vs before
    weaklfd bench recipes --a recipes/vae_weak.yaml --b recipes/paper/vae_weak.yaml   # two recipes' steps, per term
    weaklfd bench eval --num 1000                    # the 50,000-trajectory single-label protocol, FK throughput
    weaklfd bench build --repeats 3
    weaklfd bench load --repeats 3 --out load.json   # fit and eval alone and beside a 2-thread CPU load

Every count is checked when parsed: out of its range it is one line ``weaklfd: error: ...`` and exit 2.
"""

from __future__ import annotations

import argparse

from rich.console import Console

from weaklfd.commands import bounded_int

# upper bounds: far above any useful run, low enough that a typo is refused rather than run for hours
MAX_STEPS, MAX_WARMUP, MAX_REPEATS, MAX_NUM = 10_000, 1_000, 100, 100_000


def _data(p: argparse.ArgumentParser, built: bool = True) -> None:
    p.add_argument("--data", default="weak-label-lfd",
                   help="dataset folder" + (" (built if missing)" if built else "") + " (default: %(default)s)")


def _task(p: argparse.ArgumentParser) -> None:
    p.add_argument("--task", default="dabbing", choices=("dabbing", "pouring"), help="task (default: %(default)s)")


def _counts(p: argparse.ArgumentParser, steps: int, warmup: int | None = None, repeats: int | None = None,
            steps_help: str = "timed steps per run") -> None:
    p.add_argument("--steps", type=bounded_int(1, MAX_STEPS), default=steps, help=f"{steps_help} (default: %(default)s)")
    if warmup is not None:
        p.add_argument("--warmup", type=bounded_int(0, MAX_WARMUP), default=warmup, help="untimed steps first (default: %(default)s)")
    if repeats is not None:
        p.add_argument("--repeats", type=bounded_int(1, MAX_REPEATS), default=repeats,
                       help="interleaved runs of each; the medians are reported (default: %(default)s)")


def add_parser(verbs: argparse._SubParsersAction) -> None:
    p = verbs.add_parser("bench", help="benchmarks: training step overhead, evaluation, dataset build, behaviour under load")
    which = p.add_subparsers(dest="bench", metavar="BENCH", required=True)
    t = which.add_parser("train", help="Lightning fit vs a plain PyTorch loop, milliseconds per step")
    _data(t)
    _task(t)
    _counts(t, steps=60, warmup=10, repeats=5)
    t.set_defaults(run=_train)
    pr = which.add_parser("profile", help="where a plain training step's time goes (ms per step)")
    _data(pr)
    _task(pr)
    _counts(pr, steps=40, steps_help="profiled steps")
    pr.set_defaults(run=_profile)
    sp = which.add_parser("speedups", help="fit steps before and after the speed-ups (fused Adam, channels-last convolutions)")
    _data(sp)
    _task(sp)
    sp.add_argument("--recipe", default=None, help="a recipe whose model to time (default: the paper's VAE-weak)")
    _counts(sp, steps=100, warmup=10, repeats=5)
    sp.set_defaults(run=_speedups)
    rc = which.add_parser("recipes", help="two recipes' training steps interleaved, the ratio a / b, a's step by loss "
                          "term, the per-epoch extras and the estimated whole-fit ratio")
    _data(rc)
    rc.add_argument("--a", default="recipes/vae_weak.yaml", help="the recipe timed and broken down (default: %(default)s)")
    rc.add_argument("--b", default="recipes/paper/vae_weak.yaml", help="the recipe it is compared with (default: %(default)s)")
    _counts(rc, steps=100, warmup=120, repeats=4, steps_help="timed steps of each, interleaved")
    rc.add_argument("--breakdown-steps", type=bounded_int(1, MAX_STEPS), default=8,
                    help="fixed batches of the per-term breakdown, timed --repeats times (default: %(default)s)")
    rc.add_argument("--epochs", type=bounded_int(1, MAX_STEPS), default=100, help="epochs of the estimated fit (default: %(default)s)")
    rc.add_argument("--out", default=None, help="also write the results as JSON to this file (default: none)")
    rc.set_defaults(run=_recipes)
    e = which.add_parser("eval", help="seconds of the full single-label protocol; FK throughput vs pytorch-kinematics")
    _data(e, built=False)
    e.add_argument("--ckpt", default=None, help="a dabbing checkpoint (default: a fresh model; the cost does not depend on weights)")
    e.add_argument("--num", type=bounded_int(1, MAX_NUM), default=1000,
                   help="samples per test scene and label (paper: 1000; default: %(default)s)")
    e.set_defaults(run=_eval)
    b = which.add_parser("build", help="seconds to build both datasets")
    b.add_argument("--repeats", type=bounded_int(1, MAX_REPEATS), default=3, help="builds; the median is reported (default: %(default)s)")
    b.set_defaults(run=_build)
    lo = which.add_parser("load", help="a short fit and the single-label protocol alone and beside a 2-thread CPU load, "
                          "with the project's thread policy and with torch's defaults")
    _data(lo)
    lo.add_argument("--recipe", default="recipes/vae_weak.yaml", help="the recipe whose model is fitted (default: %(default)s)")
    _counts(lo, steps=20, warmup=5, repeats=3, steps_help="timed fit steps per run")
    lo.add_argument("--num", type=bounded_int(1, MAX_NUM), default=100,
                    help="evaluation samples per test scene and label (bench eval's protocol has 1000; default: %(default)s)")
    lo.add_argument("--modes", nargs="+", default=["weaklfd", "default"], choices=("weaklfd", "default"),
                    help="thread settings to measure: weaklfd (passive OpenMP wait, threads from the available cores), "
                    "default (torch's and OpenMP's own) (default: both)")
    lo.add_argument("--threads", type=bounded_int(1, 1024), default=None,
                    help="torch threads in the weaklfd mode (default: the cores this process may use)")
    lo.add_argument("--load-threads", type=bounded_int(1, 1024), default=2, help="threads of the matmul load (default: %(default)s)")
    lo.add_argument("--out", default=None, help="also write the results as JSON to this file (default: none)")
    lo.set_defaults(run=_load)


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


def _recipes(args: argparse.Namespace) -> int:
    from weaklfd.bench_recipes import bench_recipes
    from weaklfd.evaluation import write_json

    r = bench_recipes(args.a, args.b, args.data, args.steps, args.warmup, args.breakdown_steps, args.repeats, args.epochs)
    console = Console(soft_wrap=True)
    out = lambda line: console.print(line, highlight=False)  # noqa: E731
    out(f"{r['steps']} steps of each after {r['warmup']}, interleaved; torch threads {r['threads']}; CPU ms per step (wall)")
    for k in ("a", "b"):
        out(f"  {k}: {r['recipes'][k]:32s} {1000 * r['step_cpu_s'][k]:7.2f} ({1000 * r['step_wall_s'][k]:.2f})")
    out(f"step ratio a / b: {r['ratio']:.3f}")
    d = r["breakdown"]
    out(f"a's step by loss term ({1000 * d['full_s']:.2f} ms forward + backward, no optimiser): forward, total (step minus the step without it)")
    for name, share in d["share_s"].items():
        fwd = d["forward_s"].get(name)
        out(f"  {name:30s} {'' if fwd is None else f'{1000 * fwd:7.2f}':>7s}  {1000 * share:7.2f}")
    for name in ("reconstruction", "latent_regularization", "weak_labels"):
        if name in d["forward_s"]:
            out(f"  {name:30s} {1000 * d['forward_s'][name]:7.2f}  (forward)")
    out("per-epoch extras, CPU s per epoch:")
    for k in ("a", "b"):
        out(f"  {k}: " + ", ".join(f"{n} {t:.2f}" for n, t in r["extras_s"][k].items()))
    for k in ("a", "b"):
        out(f"estimated fit {k}: {r['epochs']} x ({r['steps_per_epoch'][k]} x {1000 * r['step_cpu_s'][k]:.1f} ms + "
            f"{sum(r['extras_s'][k].values()):.2f} s) = {r['fit_s'][k]:.0f} s")
    out(f"estimated whole-fit ratio a / b: {r['fit_ratio']:.3f}")
    if args.out:
        write_json(args.out, r)
        out(f"wrote {args.out}")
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

    r = bench_eval(args.data, args.ckpt, args.num)
    console = Console()
    console.print(f"single-label protocol: {r['scenes']} scenes x {r['num']} samples x 10 labels = {r['trajectories']:,} "
                  f"trajectories generated and judged in {r['seconds']:.1f} s (torch threads {r['threads']})")
    fk = r["fk_poses_per_s"]
    console.print(f"tool FK on {r['fk_poses']:,} generated poses: weaklfd {fk['weaklfd'] / 1e6:.2f} M poses/s, "
                  f"pytorch-kinematics forward_kinematics {fk['pytorch_kinematics'] / 1e6:.2f} M poses/s "
                  f"(x{fk['weaklfd'] / fk['pytorch_kinematics']:.1f}; max |difference| {r['fk_max_abs_diff']:.1e})")
    return 0


def _load(args: argparse.Namespace) -> int:
    import subprocess

    from weaklfd.bench import WORKS, bench_load
    from weaklfd.evaluation import write_json

    console = Console(soft_wrap=True)

    def uptime() -> str:
        try:
            return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
        except OSError:
            return "unknown"

    before = uptime()
    console.print(f"before: {before}", highlight=False)
    r = bench_load(args.data, args.recipe, args.steps, args.warmup, args.num, args.repeats, tuple(args.modes),
                   args.threads, args.load_threads, report=lambda line: console.print(line, highlight=False))
    r["uptime"] = {"before": before, "after": uptime()}
    console.print(f"after:  {r['uptime']['after']}", highlight=False)
    st = r["settings"]
    console.print(f"fit: {st['steps']} steps after {st['warmup']}; eval: 5 scenes x {st['num']} x 10 labels; "
                  f"load: {st['load']}; cores available {st['cores']}; medians of {st['repeats']} repeats", highlight=False)
    for mode, m in r["modes"].items():
        console.print(f"{mode}: torch threads {m['threads']} (inter-op {m['interop_threads']}), "
                      f"OMP_WAIT_POLICY {m['wait_policy'] or 'unset'}", highlight=False)
        for work in WORKS:
            w = m[work]
            unit, scale = ("ms/step", 1000) if work == "fit" else ("s", 1)
            console.print(f"  {work:4s} alone {scale * w['alone']['wall_s']:8.2f} {unit}, beside {scale * w['beside']['wall_s']:8.2f} "
                          f"{unit}: x{w['ratio']:.2f} (per repeat: {', '.join(f'{x:.2f}' for x in w['ratios'])}; "
                          f"CPU/wall alone {w['cpu_per_wall_alone']:.2f})", highlight=False)
    if args.out:
        write_json(args.out, r)
        console.print(f"wrote {args.out}", highlight=False)
    return 0
