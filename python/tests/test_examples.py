"""The examples/ scripts run, with short budgets, and reach what they print."""
import os
import re
import subprocess
import sys

import pytest

from conftest import SOURCE_DIR

EXAMPLES = os.path.join(SOURCE_DIR, "examples")


def run(script, *args):
    done = subprocess.run([sys.executable, os.path.join(EXAMPLES, script), *map(str, args)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_cmaes_example():
    out = run("cmaes_rb1.py", "--budget", 24, "--threads", 2)
    m = re.search(r"cmaes: (\d+) rollouts, best feasible phi (\S+)", out)
    assert m and int(m.group(1)) == 24, out
    phi = float(m.group(2))
    assert -1.0 <= phi <= 0.0
    assert re.search(r"whole geometry: (geometry clear|GEOMETRY TOUCHES): closest link_\d to wall", out), out


def test_optuna_example():
    out = run("optuna_rb1.py", "--budget", 6, "--threads", 2)
    m = re.search(r"optuna: (\d+) rollouts, best feasible phi (\S+) \((\d+) feasible", out)
    assert m and int(m.group(1)) == 6, out
    # The start is feasible, so there is a feasible best.
    assert int(m.group(3)) >= 1 and -1.0 <= float(m.group(2)) <= 0.0


def test_plot_example(tmp_path):
    png = tmp_path / "rollout.png"
    out = run("plot_rollout.py", "--out", png)
    assert "wrote" in out
    with open(png, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    assert png.stat().st_size > 10000
