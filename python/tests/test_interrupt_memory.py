"""Ctrl-C during evaluate, and resident memory over many evaluate calls."""
import os
import re
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import safeprio


def test_keyboard_interrupt_within_about_one_rollout():
    script = textwrap.dedent("""
        import os, signal, threading, time
        import numpy as np
        import safeprio
        problem = safeprio.Problem(safeprio.Scenario("rb1"), threads=1)
        x = problem.scenario.start
        t0 = time.perf_counter(); problem.evaluate(x); one = time.perf_counter() - t0
        X = np.tile(x, (200, 1))
        timer = threading.Timer(3 * one, lambda: os.kill(os.getpid(), signal.SIGINT))
        timer.start()
        t0 = time.perf_counter()
        try:
            problem.evaluate(X)
            print("NOT INTERRUPTED")
        except KeyboardInterrupt:
            late = time.perf_counter() - t0 - 3 * one
            print(f"interrupted one={one:.4f} late={late:.4f}")
        # The problem still works afterwards and gives the same numbers.
        phi, G = problem.evaluate(X[:2])
        assert phi[0] == phi[1]
        print("after", phi[0])
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    m = re.search(r"interrupted one=([0-9.]+) late=([-0-9.]+)", done.stdout)
    assert m, done.stdout
    one, late = float(m.group(1)), float(m.group(2))
    # At most the rollout that was running, plus the 20 ms polling period and scheduling slack.
    assert late < 1.5 * one + 0.1, done.stdout


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_no_resident_memory_growth_over_10000_evaluate_calls(tmp_path):
    # RB1 with a 5 ms episode: the same code paths (threads, arrays, rollouts)
    # at a fraction of the time.
    rb1 = safeprio.Scenario("rb1")
    text = re.sub(r"(?m)^(\s*duration:).*$", r"\1 0.005", rb1.yaml)
    assert text != rb1.yaml
    file = tmp_path / "rb1_short.yaml"
    file.write_text(text)
    problem = safeprio.Problem(safeprio.Scenario(str(file)), threads=2)
    X = np.tile(rb1.start, (2, 1))
    for _ in range(500):
        problem.evaluate(X)
    before = rss_bytes()
    for _ in range(10000):
        phi, G = problem.evaluate(X)
    grown = rss_bytes() - before
    assert grown < 1 << 20, f"resident memory grew by {grown} bytes over 10000 calls"


def test_evaluate_releases_the_gil(rb1):
    """Python code runs on another thread while evaluate works (it could not, were the GIL held)."""
    import threading
    problem = safeprio.Problem(rb1, threads=1)
    X = np.tile(rb1.start, (3, 1))
    done = threading.Event()
    worker = threading.Thread(target=lambda: (problem.evaluate(X), done.set()))
    count = 0
    worker.start()
    while not done.is_set():
        count += 1
    worker.join()
    assert count > 100000, count
