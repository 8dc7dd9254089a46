"""safeprio: learn safe soft task priorities of multi-task torque controllers.

Bindings over safeprio's C++ core (docs/PYTHON.md): scenarios, their rollouts
as a batch black-box problem with numpy arrays in and out, the registered
optimizers as ask/tell objects, whole optimization runs with their run
directory and report, and the robot models' dynamics.

    >>> import safeprio
    >>> problem = safeprio.Problem(safeprio.Scenario("rb1"), threads=2)
    >>> phi, G = problem.evaluate(problem.scenario.start)
"""

from ._safeprio import (
    Model,
    Optimizer,
    Problem,
    Rollout,
    Scenario,
    __version__,
    data_dir,
    optimize,
    optimizers,
    read_run,
    report,
)

__all__ = [
    "Model",
    "Optimizer",
    "Problem",
    "Rollout",
    "Scenario",
    "__version__",
    "data_dir",
    "optimize",
    "optimizers",
    "read_run",
    "report",
]
