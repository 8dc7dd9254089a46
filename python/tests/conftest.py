"""Shared fixtures of the Python package's tests (run by ctest: python/CMakeLists.txt).

The CLI is the reference: SAFEPRIO_EXE names the `safeprio` executable of
the same build, and every bitwise check compares against what it computes.
"""
import json
import os
import subprocess

import numpy as np
import pytest

import safeprio

EXE = os.environ.get("SAFEPRIO_EXE", "safeprio")
SOURCE_DIR = os.environ.get("SAFEPRIO_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))


def cli(*args, check=True, env=None):
    """Runs the CLI; returns the CompletedProcess (text)."""
    done = subprocess.run([EXE, *map(str, args)], capture_output=True, text=True, env=env)
    if check and done.returncode != 0:
        raise AssertionError(f"safeprio {' '.join(map(str, args))} exited {done.returncode}:\n{done.stderr}")
    return done


def cli_error(*args):
    """The CLI's one-line error message for bad input (exit status 2)."""
    done = cli(*args, check=False)
    assert done.returncode == 2, (done.returncode, done.stdout, done.stderr)
    first = done.stderr.splitlines()[0]
    assert first.startswith("safeprio: error: "), done.stderr
    return first[len("safeprio: error: "):]


def replay_matches(scenario, x, phi, g, tmp_path, name="point"):
    """True when `safeprio replay` re-simulates x to exactly (phi, g), bit for bit."""
    result = tmp_path / f"{name}.json"
    to_json = lambda v: None if not np.isfinite(v) else float(v)
    result.write_text(json.dumps({"best_params": [float(v) for v in x], "best_fitness": to_json(phi),
                                  "constraints": [to_json(v) for v in g]}))
    done = cli("replay", scenario, "--result", result, check=False)
    assert done.returncode in (0, 1), done.stderr
    return done.returncode == 0 and "matches the stored result bitwise" in done.stdout


def random_points(scenario, n, seed):
    """n points uniform in the scenario's box (a fixed seed)."""
    rng = np.random.default_rng(seed)
    return scenario.lower + rng.random((n, scenario.parameter_count)) * (scenario.upper - scenario.lower)


@pytest.fixture(scope="session")
def rb1():
    return safeprio.Scenario("rb1")


@pytest.fixture(scope="session")
def rb1_problem(rb1):
    return safeprio.Problem(rb1, threads=2)


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: long checks (ctest label slow)")
