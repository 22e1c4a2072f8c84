"""How many CPU threads weaklfd's torch runs, and how its idle OpenMP threads wait.

torch's CPU kernels run on a GNU OpenMP pool. With ``OMP_WAIT_POLICY`` unset, a thread that has
finished its part of a kernel spins (GOMP_SPINCOUNT: 300,000 turns) before it sleeps, so a training
step, whose kernels are short and separated by Python, keeps both cores of the 2-core machine busy
spinning between them; beside another program those spinning threads take the cores the other
program and their own sibling need. Measured there (docs/benchmarks.md, "Under load"): a fit step
beside a 2-thread matmul loop took 4-72x its time alone with the default policy, 2.7-2.8x with
``PASSIVE`` (fair share: 2x). So the CLI, before anything imports torch, calls :func:`configure`:

- ``OMP_WAIT_POLICY=PASSIVE`` unless the user set a policy;
- ``OMP_NUM_THREADS`` (and MKL's, OpenBLAS') to the cores this process may actually use
  (:func:`available_cpus`: its affinity mask and the cgroup's CPU quota) unless the user set
  ``OMP_NUM_THREADS``;
- torch's intra- and inter-op thread counts to the same number as soon as torch is imported.

``WEAKLFD_THREADS=N`` asks for N threads (still with the passive policy); ``WEAKLFD_THREADS=off``
leaves the environment and torch's own defaults alone. The same environment goes to the children a
study starts (:func:`thread_env`). libgomp reads the policy once, when torch loads it, which is why
this module imports nothing heavy and must run first.
"""

from __future__ import annotations

import importlib.abc
import math
import os
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from weaklfd.errors import WeakLFDError

SETTING = "WEAKLFD_THREADS"  # N, or "off": torch's and OpenMP's defaults, nothing set
OFF = "off"
MAX_THREADS = 1024
THREAD_VARIABLES = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")


class ThreadSettingError(WeakLFDError, ValueError):
    """``WEAKLFD_THREADS`` or ``OMP_NUM_THREADS`` is not a thread count."""


def _cgroup_quota(root: Path = Path("/sys/fs/cgroup")) -> float | None:
    """CPUs' worth of time the cgroup allows per period (``cpu.max`` of cgroup v2, ``cpu.cfs_quota_us`` of
    v1), or None where there is no limit or no file to read."""
    try:
        quota, period = (root / "cpu.max").read_text().split()[:2]
        return None if quota == "max" else int(quota) / int(period)
    except (OSError, ValueError):
        pass
    try:
        quota = int((root / "cpu" / "cpu.cfs_quota_us").read_text())
        period = int((root / "cpu" / "cpu.cfs_period_us").read_text())
        return None if quota <= 0 or period <= 0 else quota / period
    except (OSError, ValueError):
        return None


def available_cpus(root: Path = Path("/sys/fs/cgroup")) -> int:
    """The cores this process can actually run on: its affinity mask (``taskset``, a container's cpuset),
    no more than the cgroup's CPU quota (rounded up), at least 1. ``os.cpu_count()`` counts the machine's."""
    try:
        cpus = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not on Linux
        cpus = os.cpu_count() or 1
    quota = _cgroup_quota(root)
    if quota is not None:
        cpus = min(cpus, math.ceil(quota))
    return max(1, cpus)


def _count(value: str, name: str) -> int:
    try:
        n = int(value)
    except ValueError:
        n = 0
    if not 1 <= n <= MAX_THREADS:
        raise ThreadSettingError(f"{name} must be a thread count from 1 to {MAX_THREADS} (or {SETTING}=off), got {value!r}")
    return n


@dataclass(frozen=True)
class ThreadPolicy:
    """What :func:`policy` chose. ``threads`` None: nothing is set (``WEAKLFD_THREADS=off``)."""

    threads: int | None
    wait_policy: str | None  # the OMP_WAIT_POLICY in force, None: libgomp's default (spin, then sleep)
    source: str  # where the count came from: WEAKLFD_THREADS, OMP_NUM_THREADS, cores, off


def policy(environ: Mapping[str, str] | None = None, threads: int | None = None) -> ThreadPolicy:
    """The thread count and wait policy for a process with ``environ`` (default ``os.environ``).

    ``threads`` (a caller's option) comes first, then ``WEAKLFD_THREADS``, then a user-set
    ``OMP_NUM_THREADS``, then :func:`available_cpus`.

    Example:
        >>> policy({"OMP_NUM_THREADS": "3"})
        ThreadPolicy(threads=3, wait_policy='PASSIVE', source='OMP_NUM_THREADS')
        >>> policy({"WEAKLFD_THREADS": "off"})
        ThreadPolicy(threads=None, wait_policy=None, source='off')
    """
    environ = os.environ if environ is None else environ
    setting = environ.get(SETTING, "").strip()
    wait = environ.get("OMP_WAIT_POLICY") or None
    if threads is not None:
        return ThreadPolicy(_count(str(threads), "threads"), wait or "PASSIVE", "option")
    if setting.lower() == OFF:
        return ThreadPolicy(None, wait, OFF)
    if setting:
        return ThreadPolicy(_count(setting, SETTING), wait or "PASSIVE", SETTING)
    if environ.get("OMP_NUM_THREADS", "").strip():
        # OpenMP also takes a list ("4,2"): its first entry is this level's count
        return ThreadPolicy(_count(environ["OMP_NUM_THREADS"].split(",")[0].strip(), "OMP_NUM_THREADS"),
                            wait or "PASSIVE", "OMP_NUM_THREADS")
    return ThreadPolicy(available_cpus(), wait or "PASSIVE", "cores")


def thread_env(threads: int | None = None, environ: Mapping[str, str] | None = None) -> dict[str, str]:
    """A copy of ``environ`` (default ``os.environ``) for a child process that is to run ``threads``
    torch threads (default: :func:`policy`'s count) with the passive wait policy (unless the user chose
    one, or ``WEAKLFD_THREADS=off`` and no ``threads``)."""
    env = dict(os.environ if environ is None else environ)
    chosen = policy(env, threads)
    if chosen.threads is None:
        return env
    for key in THREAD_VARIABLES:
        env[key] = str(chosen.threads)
    env["OMP_WAIT_POLICY"] = chosen.wait_policy
    return env


def apply_to_torch(torch, threads: int) -> None:
    """torch's intra-op and inter-op pools to ``threads``; the inter-op count can be set only before its
    pool first runs work (torch raises otherwise), which a CLI process has not done when torch loads."""
    torch.set_num_threads(threads)
    try:
        torch.set_num_interop_threads(threads)
    except RuntimeError:  # the inter-op pool has already started: its size is fixed
        pass


class _AfterImport(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """A one-shot import hook: loads ``name`` with its own loader, then calls ``then(module)``."""

    def __init__(self, name: str, then):
        self.name, self.then, self.loader = name, then, None

    def find_spec(self, fullname, path, target=None):
        if fullname != self.name:
            return None
        sys.meta_path.remove(self)
        from importlib.util import find_spec

        spec = find_spec(fullname)
        if spec is None or spec.loader is None:
            return spec
        self.loader, spec.loader = spec.loader, self
        return spec

    def create_module(self, spec):
        return self.loader.create_module(spec)

    def exec_module(self, module):
        module.__loader__ = module.__spec__.loader = self.loader  # the module keeps its own loader
        self.loader.exec_module(module)
        self.then(module)


def configure(environ: dict[str, str] | None = None) -> ThreadPolicy:
    """Set this process's thread environment (see the module docstring) and size torch's pools when it
    is imported. Where torch is imported already (the CLI called from Python), its pools and wait
    policy are the host process's and stay as they are; the environment still goes to children.
    Returns the policy chosen."""
    environ = os.environ if environ is None else environ
    chosen = policy(environ)
    if chosen.threads is None:
        return chosen
    environ.update(thread_env(environ=environ))
    if "torch" not in sys.modules and not any(isinstance(f, _AfterImport) for f in sys.meta_path):
        sys.meta_path.insert(0, _AfterImport("torch", lambda torch: apply_to_torch(torch, chosen.threads)))
    return chosen
