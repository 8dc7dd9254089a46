#!/usr/bin/env python3
"""One RB1 rollout plotted with matplotlib (Agg backend): priorities, task errors, distances, torques.

The parameters are the scenario's start, or a run's best (--result DIR/result.json).

    python3 examples/plot_rollout.py --out rollout.png [--result runs/rb1/result.json]
"""
import argparse
import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import safeprio  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="rb1")
    parser.add_argument("--result", help="result.json whose best_params to plot (default: the scenario's start)")
    parser.add_argument("--out", default="rollout.png")
    args = parser.parse_args()

    scenario = safeprio.Scenario(args.scenario)
    if args.result:
        with open(args.result) as f:
            x = np.array(json.load(f)["best_params"], dtype=float)
    else:
        x = scenario.start
    r = safeprio.Problem(scenario, threads=1).rollout(x)

    fig, axes = plt.subplots(4, 1, figsize=(8, 10), sharex=True)
    for i, name in enumerate(scenario.task_names):
        axes[0].plot(r.time, r.alpha[:, i], label=name)
        axes[1].plot(r.time, r.task_errors[:, i], label=name)
    axes[0].set_ylabel("priority α")
    axes[1].set_ylabel("task error")
    pairs = [n[len("dist_"):] for n in r.columns if n.startswith("dist_")]
    for i, pair in enumerate(pairs):
        axes[2].plot(r.time, r.distances[:, i], label=pair.replace("__", " to "))
    axes[2].set_ylabel("distance (m)")
    for j, joint in enumerate(scenario.joint_names):
        axes[3].plot(r.time, r.torques[:, j], label=joint)
    axes[3].set_ylabel("torque (N m)")
    axes[3].set_xlabel("t (s)")
    for ax in axes:
        ax.legend(fontsize="x-small", ncol=3)
        ax.grid(alpha=0.3)
    fig.suptitle(f"{scenario.name}: φ = {r.fitness:.4f}, {r.violated} of {len(r.constraints)} constraints violated")
    fig.tight_layout()
    fig.savefig(args.out, dpi=80)
    print(f"wrote {args.out} ({len(r.time)} samples, phi {r.fitness:.6f})")


if __name__ == "__main__":
    main()
