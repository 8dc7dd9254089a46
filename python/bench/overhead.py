#!/usr/bin/env python3
"""Overhead of safeprio.Problem.evaluate over the C++ batch evaluator (docs/PYTHON.md).

Evaluates the same 64 RB1 points (the start plus N(0, 2.8^2) noise, clipped
to the box, numpy seed 7) on 2 threads through the Python package and
through build/bin/batch_points_bench (BatchEvaluator::evaluate), alternating
the two ROUNDS times, and prints the median wall times and process CPU times
(every thread) and their ratios.

    PYTHONPATH=build/python python3 python/bench/overhead.py --bench build/bin/batch_points_bench
"""
import argparse
import json
import os
import resource
import statistics
import subprocess
import tempfile
import time

import numpy as np

import safeprio


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bench", required=True, help="build/bin/batch_points_bench")
    parser.add_argument("--points", type=int, default=64)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()

    scenario = safeprio.Scenario("rb1")
    rng = np.random.default_rng(7)
    X = np.clip(scenario.start + 2.8 * rng.standard_normal((args.points, scenario.parameter_count)),
                scenario.lower, scenario.upper)
    problem = safeprio.Problem(scenario, threads=args.threads)
    problem.evaluate(X[: args.threads])  # create the workers, as the C++ benchmark does
    with tempfile.TemporaryDirectory() as tmp:
        points = os.path.join(tmp, "points.csv")
        np.savetxt(points, X, delimiter=",", fmt="%.17g")
        env = dict(os.environ, SAFEPRIO_BENCH_POINTS=points, SAFEPRIO_BENCH_SCENARIO=scenario.source_file)
        py_s, cpp_s, py_cpu, cpp_cpu = [], [], [], []
        for _ in range(args.rounds):
            c0 = cpu_s()
            t0 = time.perf_counter()
            problem.evaluate(X)
            py_s.append(time.perf_counter() - t0)
            py_cpu.append(cpu_s() - c0)
            done = subprocess.run([args.bench, f"--benchmark_filter=BM_BatchPoints/{args.threads}/",
                                   "--benchmark_min_time=0.01", "--benchmark_format=json"],
                                  env=env, capture_output=True, text=True, check=True)
            run = json.loads(done.stdout)["benchmarks"][0]
            assert run["points"] == args.points
            cpp_s.append(run["real_time"] / 1000.0 if run["time_unit"] == "ms" else run["real_time"])
            cpp_cpu.append(run["process_cpu_s"])
    for what, a, b in (("wall", py_s, cpp_s), ("cpu", py_cpu, cpp_cpu)):
        py, cpp = statistics.median(a), statistics.median(b)
        print(f"{what}: {args.points} RB1 points on {args.threads} threads, median of {args.rounds}: "
              f"Problem.evaluate {py:.3f} s, BatchEvaluator::evaluate {cpp:.3f} s, ratio {py / cpp:.4f}")
        print("  python:", " ".join(f"{t:.3f}" for t in a))
        print("  c++:   ", " ".join(f"{t:.3f}" for t in b))


def cpu_s():
    """CPU time of this process, every thread (s)."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


if __name__ == "__main__":
    main()
