#!/usr/bin/env python3
"""RB1 with the `cmaes` library's CMA-ES (Debian python3-cmaes) through safeprio.Problem.

The constraints are handled by ranking (Deb's feasibility rule): a feasible
candidate's cost is -phi (phi in [-1, 0] on RB1), an infeasible one's
1 + its summed violation, so every feasible point ranks before every
infeasible one. Each generation is one batch on the evaluator's threads. The
best is then audited with the robot's whole geometry (Problem.audit).

    python3 examples/cmaes_rb1.py --budget 300 --threads 2
"""
import argparse

import numpy as np
from cmaes import CMA

import safeprio


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="rb1")
    parser.add_argument("--budget", type=int, default=300, help="rollouts")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()

    scenario = safeprio.Scenario(args.scenario)
    problem = safeprio.Problem(scenario, threads=args.threads)
    bounds = np.column_stack([scenario.lower, scenario.upper])
    # The scenario's start and initial step (optimizer.exploration 0.1 x the box width).
    sigma = 0.1 * float(np.mean(scenario.upper - scenario.lower))
    cma = CMA(mean=scenario.start.copy(), sigma=sigma, bounds=bounds, seed=args.seed)

    best_phi, best_x, used = -np.inf, None, 0
    while used < args.budget:
        n = min(cma.population_size, args.budget - used)
        X = np.array([cma.ask() for _ in range(cma.population_size)])
        phi, G = problem.evaluate(X[:n])
        used += n
        violation = np.maximum(G, 0.0).sum(axis=1)
        feasible = violation == 0.0
        cost = np.where(feasible, -phi, 1.0 + violation)
        for i in np.flatnonzero(feasible):
            if phi[i] > best_phi:
                best_phi, best_x = phi[i], X[i]
        if n < cma.population_size:
            break  # the budget ends inside a generation
        cma.tell(list(zip(X, cost)))
    print(f"cmaes: {used} rollouts, best feasible phi {best_phi:.6f}")
    if best_x is not None:
        print("best x:", ",".join(repr(float(v)) for v in best_x))
        # Feasible is judged at the scenario's constraints (on RB1 a few check
        # points); the audit re-simulates the best with every link's geometry.
        print("whole geometry:", problem.audit(best_x)["summary"])


if __name__ == "__main__":
    main()
