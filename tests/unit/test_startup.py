"""Start-up: --help imports nothing heavy, and the thread policy is set before torch loads and reaches it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from weaklfd.threads import ThreadSettingError, available_cpus, policy, thread_env

HEAVY = ("torch", "lightning", "datasets", "pandas", "pyarrow")

# runs the CLI in a fresh interpreter and reports which heavy modules it imported
PROBE = """
import json, sys
from weaklfd.cli import main
try:
    code = main(sys.argv[1:])
except SystemExit as exit_:
    code = exit_.code
print(json.dumps({"code": code, "heavy": [m for m in %r if m in sys.modules]}), file=sys.stderr)
""" % (HEAVY,)


def _clean_env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMP_", "MKL_", "OPENBLAS_", "WEAKLFD_"))}
    env.update(extra)
    return env


def _cli(*argv: str) -> dict:
    done = subprocess.run([sys.executable, "-c", PROBE, *argv], capture_output=True, text=True, env=_clean_env(),
                          timeout=120)
    return json.loads(done.stderr.strip().splitlines()[-1])


@pytest.mark.parametrize("argv", [["--help"], ["generate", "--help"], ["data", "build", "--help"],
                                  ["bench", "load", "--help"], ["reproduce", "--help"], ["evaluate", "--help"]])
def test_help_imports_no_torch_lightning_or_datasets(argv):
    seen = _cli(*argv)
    assert seen == {"code": 0, "heavy": []}


def test_usage_errors_import_nothing_heavy_either():
    seen = _cli("bench", "train", "--steps", "0")
    assert seen == {"code": 2, "heavy": []}


def test_the_cli_sets_the_passive_policy_before_torch_loads():
    # main([]) is a usage error: it prints to stderr only and leaves stdout to the probe
    script = ("import os, sys; from weaklfd.cli import main; main([])\n"
              "import torch; print(os.environ['OMP_WAIT_POLICY'], os.environ['OMP_NUM_THREADS'], torch.get_num_threads(),"
              " torch.get_num_interop_threads(), type(torch.__loader__).__name__)")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=_clean_env(), timeout=120)
    cores = available_cpus()
    assert out.stdout.split() == ["PASSIVE", str(cores), str(cores), str(cores), "SourceFileLoader"], out.stderr


def test_the_user_s_settings_win():
    script = ("import os; from weaklfd.cli import main; main([])\n"
              "import torch; print(os.environ['OMP_WAIT_POLICY'], torch.get_num_threads(), torch.get_num_interop_threads())")
    env = _clean_env(OMP_WAIT_POLICY="ACTIVE", OMP_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=120)
    assert out.stdout.split() == ["ACTIVE", "1", "1"], out.stderr
    off = subprocess.run([sys.executable, "-c", "import os; from weaklfd.cli import main; main([]);"
                          " print(os.environ.get('OMP_WAIT_POLICY'), os.environ.get('OMP_NUM_THREADS'))"],
                         capture_output=True, text=True, env=_clean_env(WEAKLFD_THREADS="off"), timeout=120)
    assert off.stdout.split()[-2:] == ["None", "None"], off.stderr


def test_a_bad_thread_setting_is_one_line():
    done = subprocess.run([sys.executable, "-m", "weaklfd.cli", "--help"], capture_output=True, text=True,
                          env=_clean_env(WEAKLFD_THREADS="many"), timeout=120)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        "weaklfd: error: WEAKLFD_THREADS must be a thread count from 1 to 1024 (or WEAKLFD_THREADS=off), got 'many'"]


def test_policy_order_and_child_environment():
    assert policy({}, threads=3).threads == 3
    assert policy({"WEAKLFD_THREADS": "2", "OMP_NUM_THREADS": "5"}).threads == 2
    assert policy({"OMP_NUM_THREADS": "4,1"}).threads == 4
    assert policy({}).threads == available_cpus() and policy({}).wait_policy == "PASSIVE"
    with pytest.raises(ThreadSettingError):
        policy({"OMP_NUM_THREADS": "0"})
    env = thread_env(1, {"PATH": "/bin", "OMP_WAIT_POLICY": "ACTIVE"})
    assert env == {"PATH": "/bin", "OMP_WAIT_POLICY": "ACTIVE", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                   "OPENBLAS_NUM_THREADS": "1"}
    assert thread_env(None, {"WEAKLFD_THREADS": "off"}) == {"WEAKLFD_THREADS": "off"}


def test_available_cpus_reads_the_cgroup_quota(tmp_path: Path):
    (tmp_path / "cpu.max").write_text("150000 100000\n")
    assert available_cpus(tmp_path) == min(2, len(os.sched_getaffinity(0)))
    (tmp_path / "cpu.max").write_text("max 100000\n")
    assert available_cpus(tmp_path) == len(os.sched_getaffinity(0))
    (tmp_path / "cpu.max").unlink()
    (tmp_path / "cpu").mkdir()
    (tmp_path / "cpu" / "cpu.cfs_quota_us").write_text("50000\n")
    (tmp_path / "cpu" / "cpu.cfs_period_us").write_text("100000\n")
    assert available_cpus(tmp_path) == 1
