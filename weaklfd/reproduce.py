"""The paper's study in one call: train every variant and seed from its recipe, evaluate each, and
write the tables, the pooled metrics and the figures.

    weaklfd reproduce --task dabbing --out results/dabbing --epochs 100 --seeds 0 1 2

Layout of ``out``::

    runs/<variant>/seed_<s>/          Lightning's log folder (config.yaml, metrics.csv, checkpoints/)
    logs/<variant>-seed_<s>-fit.log   the training's console output
    eval/<variant>/seed_<s>/metrics.json   ``weaklfd evaluate`` of the run's last.ckpt
    metrics.json  tables.md  figures/

Trainings are the recipes run as they are (``weaklfd fit --config recipes/...``) with the study's
settings passed as command-line overrides (epochs, seed, logger folder): a finished run (its
last.ckpt holds the asked-for epochs) is reused, an interrupted one resumed from its last.ckpt,
and an evaluation whose metrics.json matches the checkpoint's hash and the settings is reused, so
a rerun after everything finished only rewrites the tables and figures. Checkpoints are not
committed: in a fresh clone a run whose metrics.json holds the asked-for epochs and settings is
*recorded*, summarised from that file and left alone (``--reevaluate`` trains it again), so seeds can
be added to a committed study without losing or retraining the others.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from weaklfd.checkpoint import read_checkpoint
from weaklfd.conditioning import PAPER_DRAWS, changed_draws, check_emphasis, check_spread, drawn_emphasis
from weaklfd.errors import WeakLFDError
from weaklfd.evaluation import METRICS_FILE, read_metrics
from weaklfd.provenance import VARIANTS, sha256_file
from weaklfd.schema import task_schema
from weaklfd.study import write_study
from weaklfd.threads import thread_env

RECIPE_FOLDERS = {"dabbing": ".", "pouring": "pouring"}  # recipes/<folder>/<variant>.yaml


class ReproduceError(WeakLFDError, ValueError):
    """A study that cannot run: unknown variant, missing recipe, a run with more epochs than asked."""


def default_recipes_dir() -> Path:
    """``./recipes`` if it exists, else the checkout's recipes folder beside the package."""
    here = Path("recipes")
    return here if here.is_dir() else Path(__file__).resolve().parents[1] / "recipes"


def recipe_path(task: str, variant: str, recipes_dir: str | Path | None = None) -> Path:
    """The recipe of a variant: ``recipes/<variant>.yaml`` (dabbing), ``recipes/pouring/<variant>.yaml``."""
    if task not in RECIPE_FOLDERS:
        raise ReproduceError(f"unknown task {task!r}; tasks are: {', '.join(RECIPE_FOLDERS)}")
    if variant not in VARIANTS:
        raise ReproduceError(f"unknown variant {variant!r}; variants are: {', '.join(VARIANTS)}")
    path = Path(recipes_dir or default_recipes_dir()) / RECIPE_FOLDERS[task] / f"{variant}.yaml"
    if not path.is_file():
        raise ReproduceError(f"recipe {path} does not exist")
    return path


@dataclass
class Run:
    """One training (variant x seed) of the study and where its files go."""

    task: str
    variant: str
    seed: int
    recipe: Path
    out: Path

    @property
    def name(self) -> str:
        return f"{self.variant}/seed_{self.seed}"

    @property
    def run_dir(self) -> Path:
        return self.out / "runs" / self.variant / f"seed_{self.seed}"

    @property
    def last_ckpt(self) -> Path:
        return self.run_dir / "checkpoints" / "last.ckpt"

    @property
    def eval_dir(self) -> Path:
        return self.out / "eval" / self.variant / f"seed_{self.seed}"

    @property
    def metrics_path(self) -> Path:
        return self.eval_dir / METRICS_FILE

    def log_path(self, what: str) -> Path:
        return self.out / "logs" / f"{self.variant}-seed_{self.seed}-{what}.log"

    def epochs_done(self) -> int:
        """Training epochs completed by the run's last.ckpt (0 without one)."""
        if not self.last_ckpt.is_file():
            return 0
        return int(read_checkpoint(self.last_ckpt, task=self.task).get("epoch", -1)) + 1


def plan_runs(task: str, variants: list[str], seeds: list[int], out: str | Path, recipes_dir: str | Path | None = None) -> list[Run]:
    """Every (variant, seed) of the study, recipes checked before anything starts."""
    if not variants:
        raise ReproduceError("no variants to run")
    if not seeds or any(s < 0 for s in seeds):
        raise ReproduceError(f"seeds must be non-negative integers, got {seeds}")
    runs = [Run(task, v, s, recipe_path(task, v, recipes_dir), Path(out)) for v in dict.fromkeys(variants) for s in dict.fromkeys(seeds)]
    # the adversarial variants take longest (two optimisers): start them first
    return sorted(runs, key=lambda r: (not r.variant.startswith("aae"), VARIANTS.index(r.variant), r.seed))


def fit_command(run: Run, epochs: int, data: str | Path, resume: bool) -> list[str]:
    """``weaklfd fit`` of the run's recipe with the study's overrides."""
    cmd = [
        sys.executable, "-m", "weaklfd.cli", "fit", "--config", str(run.recipe),
        "--seed_everything", str(run.seed),
        "--model.noise_seed", str(run.seed),  # the training's noise stream follows the seed too
        "--trainer.max_epochs", str(epochs),
        "--trainer.default_root_dir", str(run.run_dir),
        "--trainer.logger.init_args.save_dir", str(run.out / "runs"),
        "--trainer.logger.init_args.name", run.variant,
        "--trainer.logger.init_args.version", f"seed_{run.seed}",
        "--data.path", str(data),
    ]
    if resume:
        cmd += ["--ckpt_path", str(run.last_ckpt)]
    return cmd


def evaluate_command(run: Run, data: str | Path, num: int, eval_seed: int, draws: dict | None = None) -> list[str]:
    """``weaklfd evaluate`` of the run's last.ckpt into its eval folder; ``draws``: ``spread`` and
    ``emphasis``, each given as a flag (the paper's where absent, :data:`~weaklfd.conditioning.PAPER_DRAWS`)."""
    draws = {**PAPER_DRAWS, **(draws or {})}
    flags = [arg for name in PAPER_DRAWS for arg in (f"--{name}", repr(draws[name]))]
    return [
        sys.executable, "-m", "weaklfd.cli", "evaluate", "--ckpt", str(run.last_ckpt), "--data", str(data),
        "--out", str(run.eval_dir), "--num", str(num), "--seed", str(eval_seed), "--recipe", str(run.recipe), "--quiet",
    ] + flags


def evaluation_is_recorded(run: Run, epochs: int, num: int, eval_seed: int, draws: dict | None = None) -> bool:
    """The run has no last.ckpt (checkpoints are not committed: a fresh clone of a committed study) but
    its metrics.json is of a checkpoint of these epochs, evaluated with these settings."""
    if run.last_ckpt.is_file() or not run.metrics_path.is_file():
        return False
    try:
        metrics = read_metrics(run.metrics_path)
    except WeakLFDError:
        return False
    return (
        metrics.get("num") == num and metrics.get("seed") == eval_seed
        and changed_draws(metrics) == changed_draws(draws or {})
        and metrics.get("model", {}).get("epoch") == epochs
    )


def evaluation_is_current(run: Run, num: int, eval_seed: int, draws: dict | None = None) -> bool:
    """The run's metrics.json exists, is of its current last.ckpt, and used these settings."""
    if not run.metrics_path.is_file() or not run.last_ckpt.is_file():
        return False
    try:
        metrics = read_metrics(run.metrics_path)
    except WeakLFDError:
        return False
    return (
        metrics.get("num") == num and metrics.get("seed") == eval_seed
        and changed_draws(metrics) == changed_draws(draws or {})
        and metrics.get("model", {}).get("checkpoint_sha256") == sha256_file(run.last_ckpt)
    )


@dataclass
class Job:
    """A subprocess of the study (a training or an evaluation), with its log file."""

    run: Run
    kind: str  # "fit" or "evaluate"
    cmd: list[str]
    process: subprocess.Popen | None = None
    log: object = None
    started: float = 0.0
    then: list["Job"] = field(default_factory=list)  # queued when this one succeeds


def _env(threads: int) -> dict[str, str]:
    """A child's environment: ``threads`` torch threads, OpenMP's passive wait (unless the user chose a
    policy), the same rule as the CLI's own (:mod:`weaklfd.threads`)."""
    env = thread_env(threads)
    env.setdefault("PYTHONUNBUFFERED", "1")
    return env


PR_SET_PDEATHSIG = 1  # linux/prctl.h
STOP_WAIT = 10.0  # seconds a stopped child has to finish its step before it is killed


def _die_with_parent(parent: int) -> Callable[[], None]:
    """The child's ``preexec_fn``: the kernel sends it SIGTERM when the study's process dies (``kill -9``
    included), so no training outlives the study and holds its run folder. Linux only; elsewhere a no-op."""

    def preexec() -> None:
        try:
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
        except (OSError, AttributeError):
            return
        if os.getppid() != parent:  # the parent died before the line above: nobody is left to signal it
            os.kill(os.getpid(), signal.SIGTERM)

    return preexec


def start_job(cmd: list[str], log, threads: int) -> subprocess.Popen:
    """A child in its own process group (its data-loader workers too), ended with the study (:func:`_die_with_parent`)."""
    return subprocess.Popen(
        cmd, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=_env(threads),
        preexec_fn=_die_with_parent(os.getpid()), process_group=0,
    )


def stop_jobs(processes: list[subprocess.Popen], wait: float = STOP_WAIT) -> None:
    """SIGTERM to each child's process group, then SIGKILL to those still running after ``wait`` seconds."""
    live = [p for p in processes if p.poll() is None]
    for sig in (signal.SIGTERM, signal.SIGKILL):
        for process in live:
            try:
                os.killpg(process.pid, sig)
            except (ProcessLookupError, PermissionError):
                pass
        deadline = time.monotonic() + wait
        for process in live:
            try:
                process.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
        live = [p for p in live if p.poll() is None]
        if not live:
            return


def run_jobs(jobs: list[Job], parallel: int, threads: int, report: Callable[[str], None] = print) -> list[Job]:
    """Run jobs ``parallel`` at a time with ``threads`` torch threads each; returns the failed ones.

    A job's follow-ups (its evaluation) are queued when it succeeds. Ctrl-C, an error, or the end of the
    study stops every child and its process group; a child also ends when the study's process is killed.
    """
    pending, active, failed = list(jobs), [], []
    try:
        while pending or active:
            while pending and len(active) < parallel:
                job = pending.pop(0)
                path = job.run.log_path(job.kind)
                path.parent.mkdir(parents=True, exist_ok=True)
                job.log = open(path, "a")  # a resumed run keeps its earlier output
                job.started = time.perf_counter()
                job.process = start_job(job.cmd, job.log, threads)
                report(f"start {job.kind:8s} {job.run.name}  (log {path})")
                active.append(job)
            time.sleep(0.5)
            for job in [j for j in active if j.process.poll() is not None]:
                active.remove(job)
                job.log.close()
                took = time.perf_counter() - job.started
                if job.process.returncode == 0:
                    report(f"done  {job.kind:8s} {job.run.name}  {took:.0f} s")
                    pending = job.then + pending
                else:
                    tail = _last_line(job.run.log_path(job.kind))
                    report(f"FAIL  {job.kind:8s} {job.run.name}  exit {job.process.returncode}: {tail}")
                    failed.append(job)
    finally:  # Ctrl-C or an error here: no child is left running (nor its group: data-loader workers)
        stop_jobs([job.process for job in active if job.process is not None])
        for job in active:
            if job.log is not None and not job.log.closed:
                job.log.close()
    return failed


def _last_line(path: Path) -> str:
    try:
        lines = [ln.strip() for ln in path.read_text(errors="replace").splitlines() if ln.strip()]
    except OSError:
        return ""
    return lines[-1][:300] if lines else ""


def prepare(
    run: Run, epochs: int, data: str | Path, num: int, eval_seed: int, reevaluate: bool, train: bool, draws: dict | None = None
) -> tuple[str, Job | None]:
    """What a run needs: ("reuse" | "resume" | "train" | "evaluate" | "current" | "recorded" | "missing", its job).

    ``recorded``: no checkpoint, but a metrics.json of these epochs and settings (a committed study in a
    fresh clone): summarised as it is, never deleted or retrained, unless ``reevaluate``."""
    if not reevaluate and evaluation_is_recorded(run, epochs, num, eval_seed, draws):
        return "recorded", None
    done = run.epochs_done()
    if done > epochs:
        raise ReproduceError(f"run {run.run_dir} has {done} epochs, more than the {epochs} asked; use another --out or --epochs {done}")
    evaluate = Job(run, "evaluate", evaluate_command(run, data, num, eval_seed, draws))
    if done == epochs:
        if not reevaluate and evaluation_is_current(run, num, eval_seed, draws):
            return "current", None
        return "evaluate", evaluate
    if not train:
        return "missing", None
    if done == 0 and run.run_dir.exists():
        shutil.rmtree(run.run_dir)  # a start that left no checkpoint: nothing to keep
    state = "resume" if done > 0 else "train"
    return state, Job(run, "fit", fit_command(run, epochs, data, resume=done > 0), then=[evaluate])


def reproduce(
    task: str = "dabbing",
    out: str | Path = "results/dabbing",
    epochs: int = 100,
    seeds: list[int] = (0,),
    variants: list[str] = VARIANTS,
    data: str | Path = "weak-label-lfd",
    num: int = 1000,
    eval_seed: int = 0,
    parallel: int = 2,
    threads: int = 1,
    recipes_dir: str | Path | None = None,
    train: bool = True,
    reevaluate: bool = False,
    figures: bool = True,
    report: Callable[[str], None] = print,
    spread: float = 1.0,
    emphasis: float | None = None,
) -> dict:
    """Train, evaluate and summarise the study; returns the pooled metrics (also in ``out/metrics.json``).

    Args:
        task: ``dabbing`` or ``pouring``.
        out: the study's folder.
        epochs: training epochs of every run (paper: 100).
        seeds: training seeds (``seed_everything`` and the model's noise seed).
        variants: recipes to run, of :data:`VARIANTS`.
        data: dataset folder.
        num: trajectories per scene and label in the evaluation (paper: 1000).
        eval_seed: seed of the evaluation's latent draws.
        parallel: trainings (and evaluations) run at the same time.
        threads: torch threads of each.
        recipes_dir: the recipes folder (default: ./recipes, else the checkout's).
        train: False only evaluates and summarises runs that are already finished.
        reevaluate: evaluate again even where a current metrics.json exists.
        figures: draw the figures.
        report: where progress lines go.
        spread: scale of the evaluation's latent draws around their Gaussians' means (1: the paper).
        emphasis: how far the evaluation pushes each specified effort label along its axis (1: the paper;
            None: the task's, :func:`~weaklfd.conditioning.default_emphasis`).
    """
    if epochs < 1:
        raise ReproduceError(f"--epochs must be a positive integer, got {epochs}")
    if parallel < 1 or threads < 1:
        raise ReproduceError(f"--jobs and --threads must be positive, got {parallel} and {threads}")
    emphasis = drawn_emphasis(task_schema(task).groups, check_emphasis(emphasis, "--emphasis", task))
    draws = {"spread": check_spread(spread, "--spread"), "emphasis": emphasis}
    if not Path(data).is_dir():
        raise ReproduceError(f"dataset folder {data} does not exist; build it with `weaklfd data build --out {data}`")
    out = Path(out)
    runs = plan_runs(task, list(variants), list(seeds), out, recipes_dir)
    jobs, missing = [], []
    for run in runs:
        state, job = prepare(run, epochs, data, num, eval_seed, reevaluate, train, draws)
        report(f"{run.name:18s} {state}")
        if job is not None:
            jobs.append(job)
        if state == "missing":
            missing.append(run)
    started = time.perf_counter()
    failed = run_jobs(jobs, parallel, threads, report) if jobs else []
    if jobs:
        report(f"trainings and evaluations took {time.perf_counter() - started:.0f} s ({parallel} at a time, {threads} thread(s) each)")
    finished = [r for r in runs if r.metrics_path.is_file() and r not in missing and all(f.run is not r for f in failed)]
    summary = write_study(task, out, finished, epochs, num, data=data, figures=figures, report=report, recipes_dir=recipes_dir)
    if failed or missing:
        names = ", ".join(sorted({f.run.name for f in failed} | {r.name for r in missing}))
        raise ReproduceError(f"{len(failed) + len(missing)} run(s) not finished ({names}); tables written for the others; see {out / 'logs'}")
    return summary
