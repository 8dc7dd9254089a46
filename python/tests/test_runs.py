"""Rollouts, optimizers, optimize() and the run directory against the CLI's."""
import json
import os

import numpy as np
import pytest

import safeprio
from conftest import cli, cli_error

BUDGET = 8


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    """A short CLI run of RB1 (the reference run directory)."""
    out = tmp_path_factory.mktemp("cli") / "run"
    cli("optimize", "rb1", "--budget", BUDGET, "--reps", 2, "--threads", 2, "--seed", 5, "--quiet", "--no-report",
        "--out", out)
    return out


def read_csv(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def test_rollout_holds_best_rollout_csv(cli_run, rb1, rb1_problem):
    result = json.loads((cli_run / "result.json").read_text())
    r = rb1_problem.rollout(np.array(result["best_params"]))
    header, data = read_csv(cli_run / "best_rollout.csv")
    assert r.columns == header
    assert r.data.shape == data.shape and r.data.tobytes() == data.tobytes()
    assert r.fitness == result["best_fitness"] and list(r.constraints) == result["constraints"]
    dof, tasks = len(rb1.joint_names), len(rb1.task_names)
    assert np.array_equal(r.time, data[:, 0])
    assert r.q.shape == (len(data), dof) and np.array_equal(r.q[:, 0], r.column("q_" + rb1.joint_names[0]))
    assert np.array_equal(r.qd[:, -1], r.column("qd_" + rb1.joint_names[-1]))
    assert np.array_equal(r.torques[:, 3], r.column("u_" + rb1.joint_names[3]))
    assert np.array_equal(r.alpha, np.column_stack([r.column("alpha_" + t) for t in rb1.task_names]))
    assert np.array_equal(r.task_errors[:, 1], r.column("err_elbow"))
    assert r.distances.shape == (len(data), 4) and np.array_equal(r.distances[:, 3], r.column("dist_dh_frame_4__wall"))
    with pytest.raises(KeyError):
        r.column("nope")


def test_simulate_out_csv_equals_rollout(rb1, rb1_problem, tmp_path):
    csv = tmp_path / "start.csv"
    cli("simulate", "rb1", "--params", ",".join(repr(v) for v in rb1.start), "--out", csv, "--record-stride", 50)
    header, data = read_csv(csv)
    r = rb1_problem.rollout(rb1.start, record_stride=50)
    assert r.columns == header and r.data.tobytes() == data.tobytes()


def test_optimizers_registry_is_the_clis():
    names = safeprio.optimizers()
    assert "cmaes11-constrained" in names and "slsqp" in names
    message = cli_error("optimize", "rb1", "--algo", "bogus", "--budget", 1, "--out", "/nonexistent/x")
    for name in names:
        assert name in message


def test_ask_tell_loop_reproduces_a_cli_repetition(cli_run, rb1, rb1_problem):
    """Repetition 1 of the CLI run, replayed through Optimizer and Problem.evaluate."""
    opt = safeprio.Optimizer(rb1, rep=1, seed=5, budget=BUDGET)
    assert opt.name == "cmaes11-constrained" and opt.needs_feasible_start and opt.mode == "constraints_first"
    while not opt.stop():
        X = opt.ask()
        phi, G, status = rb1_problem.evaluate(X, mode=opt.mode, status=True)
        opt.tell(X, phi, G, status)
    best = opt.result()
    result = json.loads((cli_run / "result.json").read_text())
    rep = [r for r in result["repetitions"] if r["rep"] == 1][0]
    assert rep["seed"] == opt.seed
    assert best["evaluations"] == rep["evaluations"]
    assert best["fitness_best"] == rep["best_fitness"]
    assert opt.stop() and opt.mean.shape == (15,)
    assert "sigma" in opt.diagnostics()


def test_safe_method_ask_tell_loop_reproduces_a_cli_repetition(rb1, rb1_problem, tmp_path):
    """safe-trust reads margins (opt.mode "margins"); the replayed repetition is the CLI's."""
    out = tmp_path / "safe"
    cli("optimize", "rb1", "--algo", "safe-trust", "--budget", 19, "--reps", 2, "--threads", 2, "--seed", 5,
        "--quiet", "--no-report", "--out", out)
    opt = safeprio.Optimizer(rb1, algo="safe-trust", rep=1, seed=5, budget=19)
    assert opt.mode == "margins" and opt.needs_feasible_start
    unsafe = 0
    while not opt.stop():
        X = opt.ask()
        phi, G, status = rb1_problem.evaluate(X, mode=opt.mode, status=True)
        unsafe += int((G > 0).any(axis=1).sum())
        opt.tell(X, phi, G, status)
    best = opt.result()
    rep = [r for r in json.loads((out / "result.json").read_text())["repetitions"] if r["rep"] == 1][0]
    assert best["evaluations"] == rep["evaluations"] == 19
    assert best["fitness_best"] == rep["best_fitness"] and best["x_best"].tolist() == rep["best_params"]
    assert unsafe == rep["unsafe_evaluations"]


def test_optimizer_state_round_trip(rb1, rb1_problem):
    a = safeprio.Optimizer(rb1, algo="cmaes", seed=3, budget=40)
    X = a.ask()
    a.tell(X, *rb1_problem.evaluate(X))
    # A checkpoint's resume: the same settings (seed included), then the state.
    b = safeprio.Optimizer(rb1, algo="cmaes", seed=3, budget=40)
    fresh = b.ask()
    b.set_state(json.loads(json.dumps(a.state())))
    after = a.ask()
    assert np.array_equal(after, b.ask()) and not np.array_equal(after, fresh)


def test_optimizer_errors(rb1):
    with pytest.raises(ValueError, match="bogus"):
        safeprio.Optimizer(rb1, algo="bogus")
    with pytest.raises(ValueError, match="budget: expected a positive integer"):
        safeprio.Optimizer(rb1, budget=0)
    opt = safeprio.Optimizer(rb1, algo="cmaes")
    X = opt.ask()
    with pytest.raises(ValueError, match="phi: expected shape"):
        opt.tell(X, np.zeros(len(X) + 1), np.zeros((len(X), 32)))
    with pytest.raises(ValueError, match="G: expected shape"):
        opt.tell(X, np.zeros(len(X)), np.zeros((len(X), 31)))


def strip_times(result):
    """result.json without what depends on the clock (wall times) or the program (version)."""
    text = json.dumps(result, sort_keys=True)
    data = json.loads(text)

    def walk(v):
        if isinstance(v, dict):
            return {k: walk(x) for k, x in v.items() if "wall" not in k and k not in ("version", "created")}
        if isinstance(v, list):
            return [walk(x) for x in v]
        return v
    return walk(data)


def test_optimize_writes_the_clis_run_directory(cli_run, tmp_path):
    out = tmp_path / "py"
    done = safeprio.optimize("rb1", out=str(out), budget=BUDGET, reps=2, threads=2, seed=5, report=False)
    assert done["status"] == "complete"
    for f in ("config.yaml", "log.csv", "best_rollout.csv"):
        assert (out / f).read_bytes() == (cli_run / f).read_bytes(), f
    ours = json.loads((out / "result.json").read_text())
    assert strip_times(ours) == strip_times(json.loads((cli_run / "result.json").read_text()))
    assert done["best_fitness"] == ours["best_fitness"]

    run = safeprio.read_run(str(out))
    assert run["errors"] == {}
    assert run["result"]["best_fitness"] == ours["best_fitness"]
    header, data = read_csv(out / "best_rollout.csv")
    assert np.array_equal(run["rollout"]["t"], data[:, 0]) and list(run["rollout"]) == header
    assert run["config"] == (out / "config.yaml").read_text()
    files = safeprio.report(str(out))
    assert any(f.endswith("report.md") for f in files) and all(os.path.exists(f) for f in files)
    # A second run into the same directory is refused, as by the CLI.
    with pytest.raises(ValueError) as e:
        safeprio.optimize("rb1", out=str(out), budget=BUDGET)
    assert str(e.value) == cli_error("optimize", "rb1", "--budget", BUDGET, "--out", out)


def test_stop_and_resume_give_the_uninterrupted_files(cli_run, tmp_path):
    out = tmp_path / "resumed"
    scenario = safeprio.Scenario("rb1")
    first = safeprio.optimize(scenario, out=str(out), budget=BUDGET, reps=2, threads=2, seed=5, report=False,
                              stop_after=3, checkpoint_every=1)
    assert first["status"] == "stopped" and os.path.exists(first["checkpoint_file"])
    second = safeprio.optimize(scenario, out=str(out), budget=BUDGET, reps=2, threads=2, seed=5, report=False,
                               resume=True)
    assert second["status"] == "complete" and not os.path.exists(out / "checkpoint.json")
    for f in ("log.csv", "best_rollout.csv"):
        assert (out / f).read_bytes() == (cli_run / f).read_bytes(), f
    again = safeprio.optimize(scenario, out=str(out), budget=BUDGET, reps=2, threads=2, seed=5, resume=True,
                              report=False)
    assert again["status"] == "already_complete"


def test_read_run_and_report_errors(tmp_path):
    with pytest.raises(ValueError, match="not a directory"):
        safeprio.read_run(str(tmp_path / "none"))
    with pytest.raises(ValueError, match="not a directory"):
        safeprio.report(str(tmp_path / "none"))
    empty = safeprio.read_run(str(tmp_path))
    assert empty["result"] is None and "result" in empty["errors"]
