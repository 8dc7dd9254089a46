#!/usr/bin/env python3
"""RB1 with Optuna's TPE sampler and its constraints_func (Debian python3-optuna).

Each trial suggests the 15 priority parameters inside the box, evaluates one
rollout through safeprio.Problem and stores the 32 constraint values; TPE's
constraints_func reads them (feasible when every value is <= 0). The first
trial is the scenario's feasible start.

    python3 examples/optuna_rb1.py --budget 300
"""
import argparse
import warnings

import numpy as np
import optuna

import safeprio


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="rb1")
    parser.add_argument("--budget", type=int, default=300, help="rollouts (trials)")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()

    scenario = safeprio.Scenario(args.scenario)
    problem = safeprio.Problem(scenario, threads=args.threads)
    names = [f"x{i}" for i in range(scenario.parameter_count)]

    def objective(trial):
        x = np.array([trial.suggest_float(n, lo, hi) for n, lo, hi in zip(names, scenario.lower, scenario.upper)])
        phi, g = problem.evaluate(x)
        trial.set_user_attr("constraints", [float(v) for v in g])
        return phi

    def constraints(trial):
        return trial.user_attrs["constraints"]

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    # constraints_func is marked experimental in Optuna 3.1.
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    sampler = optuna.samplers.TPESampler(seed=args.seed, constraints_func=constraints)
    study = optuna.create_study(direction="maximize", sampler=sampler)
    study.enqueue_trial(dict(zip(names, map(float, scenario.start))))
    study.optimize(objective, n_trials=args.budget)

    feasible = [t for t in study.trials if all(v <= 0.0 for v in t.user_attrs["constraints"])]
    best = max(feasible, key=lambda t: t.value) if feasible else None
    print(f"optuna: {len(study.trials)} rollouts, best feasible phi "
          f"{best.value if best else float('nan'):.6f} ({len(feasible)} feasible trials)")


if __name__ == "__main__":
    main()
