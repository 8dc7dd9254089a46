"""Problem.evaluate and Problem.audit against the CLI: bitwise equality, threads, early stop, errors."""
import json
import os

import numpy as np
import pytest

import safeprio
from conftest import cli, cli_error, random_points, replay_matches


@pytest.mark.parametrize("name,points", [
    ("rb1", 3), ("rb2", 2), ("icub_e1", 1),
    pytest.param("rb1", 24, marks=pytest.mark.slow), pytest.param("rb2", 12, marks=pytest.mark.slow),
    pytest.param("icub_e1", 6, marks=pytest.mark.slow), pytest.param("icub_e2", 3, marks=pytest.mark.slow),
])
def test_random_points_bitwise_equal_to_the_cli(name, points, tmp_path):
    scenario = safeprio.Scenario(name)
    X = random_points(scenario, points, seed=25)
    if scenario.start is not None:
        X = np.vstack([scenario.start, X])
    phi, G = safeprio.Problem(scenario, threads=2).evaluate(X)
    assert phi.shape == (len(X),) and G.shape == (len(X), scenario.constraint_count)
    for i, x in enumerate(X):
        assert replay_matches(name, x, phi[i], G[i], tmp_path, f"p{i}"), f"{name} point {i}"
        # Any change of one bit is seen by the comparison.
        assert not replay_matches(name, x, np.nextafter(phi[i], 1.0), G[i], tmp_path, f"q{i}")


def test_one_and_two_threads_bitwise_equal(rb1):
    X = random_points(rb1, 6, seed=3)
    a = safeprio.Problem(rb1, threads=1).evaluate(X)
    b = safeprio.Problem(rb1, threads=2).evaluate(X)
    assert a[0].tobytes() == b[0].tobytes() and a[1].tobytes() == b[1].tobytes()
    # One point at a time gives the same as the batch.
    one = [safeprio.Problem(rb1, threads=2).evaluate(x) for x in X[:2]]
    assert [p for p, _ in one] == list(a[0][:2])
    assert all(np.array_equal(g, a[1][i]) for i, (_, g) in enumerate(one))


def test_constraints_first_stops_violating_rollouts_early(rb1, rb1_problem):
    X = np.vstack([rb1.start, random_points(rb1, 4, seed=11)])
    phi_full, G_full, status_full = rb1_problem.evaluate(X, status=True)
    phi, G, status = rb1_problem.evaluate(X, mode="constraints_first", status=True)
    violated = (G_full > 0).any(axis=1)
    assert not violated[0] and violated[1:].any()
    for i in range(len(X)):
        if violated[i]:
            assert np.isnan(phi[i]) and (G[i] > 0).any()
            assert status[i].startswith("stopped at first violation"), status[i]
            # Lower bounds of the full rollout's values (integral aggregation).
            assert (G[i] <= G_full[i]).all()
        else:
            assert phi[i] == phi_full[i] and np.array_equal(G[i], G_full[i]) and status[i] == ""
    assert status_full == [""] * len(X) or all(s == "" or s.startswith("diverged") for s in status_full)


def test_margins_are_the_worst_recorded_values(rb1, rb1_problem):
    """mode="margins": each G[j] the worst value over the rollout's samples, read
    independently off the recorded rollout for the joint limits and the wall."""
    X = np.vstack([rb1.start, random_points(rb1, 3, seed=12)])
    phi_full, G_full = rb1_problem.evaluate(X)
    phi, G, status = rb1_problem.evaluate(X, mode="margins", status=True)
    names = rb1.constraint_names
    upper6 = names.index("q_upper_joint_6")
    walls = [j for j, name in enumerate(names) if name.startswith("dist_")]
    assert len(walls) == 4  # the four check points against the wall
    q6_max = 2.0943951023931953  # the KUKA LWR's joint 6 limit (its URDF)
    for i in range(len(X)):
        safe = not (G_full[i] > 0).any()
        if not safe:  # stopped at its first violation: lower bounds, one > 0
            assert np.isnan(phi[i]) and (G[i] > 0).any() and status[i].startswith("stopped at first violation")
            continue
        assert phi[i] == phi_full[i] and (G[i] <= 0).all() and (G[i] < 0).any()
        view = rb1_problem.rollout(X[i], record_stride=10)  # the constraints' sample stride
        q6 = view.column("q_joint_6")
        assert G[i][upper6] == pytest.approx(q6.max() - q6_max, abs=1e-12)
        for j in walls:  # the recorded column of a distance is named as its constraint
            assert G[i][j] == pytest.approx(0.01 - view.column(names[j]).min(), abs=1e-12)  # clearance 0.01 m
    assert G[0][upper6] == pytest.approx(-0.5236, abs=1e-4)  # 0.52 rad to spare at the start


def test_robust_scenario_aggregates_as_the_cli(tmp_path):
    """Problem.evaluate of a robust run's best equals the aggregate the CLI ranked it by."""
    from conftest import cli
    import json
    out = tmp_path / "run"
    cli("optimize", "rb1_robust", "--budget", 2, "--reps", 1, "--threads", 2, "--no-report", "--quiet", "--out", out)
    result = json.loads((out / "result.json").read_text())
    scenario = safeprio.Scenario("rb1_robust")
    assert scenario.robust and scenario.rollouts == result["robustness"]["rollouts"]
    x = np.array(result["best_params"])
    phi, G = safeprio.Problem(scenario, threads=2).evaluate(x)
    assert phi == result["robustness"]["best_aggregate_fitness"]
    # Rollout k is the CLI's rollout k; rollout 0 (nominal) is result.json's best.
    problem = safeprio.Problem(scenario, threads=1)
    for k, stored in enumerate(result["robustness"]["best_rollouts"]):
        r = problem.rollout(x, k=k, record_stride=0)
        assert (k, r.fitness, r.violated, r.status) == (stored["rollout"], stored["fitness"], stored["violations"],
                                                         stored["status"])
    nominal = problem.rollout(x, record_stride=0)
    assert nominal.fitness == result["best_fitness"] and list(nominal.constraints) == result["constraints"]
    # Its fitness aggregate is the mean of the K (the scenario's robustness.fitness).
    assert result["robustness"]["fitness"] == "mean"
    assert np.isclose(phi, np.mean([r["fitness"] for r in result["robustness"]["best_rollouts"]]), rtol=0, atol=1e-15)


def test_out_of_box_message_is_the_clis(rb1, rb1_problem):
    x = rb1.start.copy()
    x[2] = 20.0
    cli_message = cli_error("simulate", "rb1", "--params", ",".join(repr(v) for v in x))
    with pytest.raises(ValueError) as e:
        rb1_problem.evaluate(x)
    assert str(e.value) == cli_message.replace("--params", "X", 1)
    with pytest.raises(ValueError) as e:
        rb1_problem.evaluate(np.vstack([rb1.start, x]))
    assert str(e.value) == cli_message.replace("--params", "X[1]", 1)
    cli_message = cli_error("simulate", "rb1", "--params", ",".join(repr(v) for v in x[:-1]))
    with pytest.raises(ValueError) as e:
        rb1_problem.rollout(x[:-1])
    assert str(e.value) == cli_message.replace("--params", "x", 1)


@pytest.mark.parametrize("bad,message", [
    (np.zeros((2, 3)), "X: expected 15 columns (the parameter count), got 3"),
    (np.zeros((1, 2, 15)), "X: expected an array of shape (n, 15) or (15,), got 3 dimensions"),
    (np.full(15, np.nan), "X[0]: nan is outside the search box"),
])
def test_bad_arrays_raise_value_error(rb1_problem, bad, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[")):
        rb1_problem.evaluate(bad)


def test_other_bad_arguments(rb1, rb1_problem):
    with pytest.raises(ValueError, match="mode: expected 'full', 'constraints_first' or 'margins', got 'fast'"):
        rb1_problem.evaluate(rb1.start, mode="fast")
    with pytest.raises(ValueError, match="k: expected a rollout index from 0 to 0, got 1"):
        rb1_problem.rollout(rb1.start, k=1)
    with pytest.raises(ValueError, match="record_stride: expected a non-negative integer"):
        rb1_problem.rollout(rb1.start, record_stride=-1)
    with pytest.raises(ValueError, match="not recorded"):
        rb1_problem.rollout(rb1.start, record_stride=0).q
    with pytest.raises(TypeError):
        rb1_problem.evaluate("not numbers")
    phi, G = rb1_problem.evaluate(np.zeros((0, 15)))
    assert phi.shape == (0,) and G.shape == (0, rb1.constraint_count)


def test_audit_is_the_clis_whole_geometry_audit(tmp_path):
    """Problem.audit finds what `safeprio audit` finds: the stored E1 best, safe at its check points, has its
    right hand inside the wall; the E1 start is clear. Bitwise the CLI's distances, for one or two threads."""
    baseline = os.path.join(safeprio.data_dir(), "baselines", "icub_e1.json")
    with open(baseline) as f:
        x = np.array(json.load(f)["solution"]["params"])
    cli("audit", baseline, "--out", str(tmp_path / "audit.json"), check=False)
    with open(tmp_path / "audit.json") as f:
        ref = json.load(f)["audits"][0]
    scenario = safeprio.Scenario("icub_e1")
    one = safeprio.Problem(scenario, threads=1).audit(x)
    assert one["touches"] and ref["touches"]
    assert one["violated_constraints"] == 0
    assert one["summary"] == ref["summary"]
    assert one["obstacles"] == ref["obstacles"]
    closest = min(one["obstacles"], key=lambda p: p["distance_m"])
    assert closest["link"] == "r_hand" and -0.006 < closest["distance_m"] < -0.001
    both = safeprio.Problem(scenario, threads=2).audit(np.vstack([scenario.start, x]))
    assert [a["touches"] for a in both] == [False, True]
    assert both[1]["obstacles"] == one["obstacles"]
    with pytest.raises(ValueError, match=r"X\[1\]\[0\]: nan is outside the search box"):
        safeprio.Problem(scenario, threads=1).audit(np.vstack([x, np.full(15, np.nan)]))
