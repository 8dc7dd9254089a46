"""Scenario: what it reports, and bad files with exactly the CLI's message."""
import os

import numpy as np
import pytest

import safeprio
from conftest import SOURCE_DIR, cli_error


def test_rb1_as_its_file_says(rb1):
    # assets/scenarios/rb1.yaml: 3 tasks x 5 RBFs in [-14, 14]; the LWR4+ has 7 joints;
    # joint position and torque bounds (2 x 7 each) and 4 check points x 1 obstacle.
    assert rb1.name == "rb1" and rb1.parameter_count == 15
    assert np.array_equal(rb1.lower, np.full(15, -14.0)) and np.array_equal(rb1.upper, np.full(15, 14.0))
    assert rb1.start.shape == (15,) and ((rb1.start >= -14) & (rb1.start <= 14)).all()
    assert rb1.task_names == ["end_effector", "elbow", "posture"]
    assert rb1.constraint_count == 32 and len(rb1.constraint_names) == 32
    assert rb1.constraint_families == ["joint_position"] * 14 + ["torque"] * 14 + ["distance"] * 4
    assert rb1.constraint_names[0] == "q_lower_" + rb1.joint_names[0]
    assert rb1.constraint_names[14] == "tau_lower_" + rb1.joint_names[0]
    assert rb1.constraint_names[-1] == "dist_dh_frame_4__wall"
    assert not rb1.robust and rb1.rollouts == 1
    assert rb1.algorithm == "cmaes11-constrained"
    assert os.path.samefile(rb1.source_file, os.path.join(safeprio.data_dir(), "scenarios", "rb1.yaml"))


def test_effective_yaml_reads_back_to_the_same_scenario(rb1, tmp_path):
    file = tmp_path / "rb1_effective.yaml"
    file.write_text(rb1.yaml)
    again = safeprio.Scenario(str(file))
    assert again.yaml == rb1.yaml
    assert again.constraint_names == rb1.constraint_names


def test_robust_scenario(tmp_path):
    robust = safeprio.Scenario("rb1_robust")
    assert robust.robust and robust.rollouts > 1


BAD_FILES = {
    "syntax": "name: rb1\ntasks: [\n",
    "unknown_key": "name: x\nrobot:\n  urdf: ../robots/kuka_lwr4/kuka_lwr4.urdf\n  colour: red\n",
    "bad_number": None,  # rb1.yaml with a non-numeric kp
    "bad_urdf": "name: x\nrobot:\n  urdf: nowhere.urdf\n",
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_files_raise_value_error_with_the_clis_message(case, tmp_path):
    text = BAD_FILES[case]
    if text is None:
        with open(os.path.join(SOURCE_DIR, "assets", "scenarios", "rb1.yaml")) as f:
            text = f.read().replace("kp: 70", "kp: fast")
    # Beside the bundled scenarios, so that relative robot paths resolve as theirs.
    file = tmp_path / f"{case}.yaml"
    file.write_text(text.replace("../robots/", os.path.join(safeprio.data_dir(), "robots") + "/"))
    message = cli_error("simulate", file, "--params", "0")
    with pytest.raises(ValueError) as e:
        safeprio.Scenario(str(file))
    assert str(e.value) == message
    assert str(file) in message


def test_missing_file_and_unknown_name(tmp_path):
    # The CLI's message for its scenario argument, after CLI11's "scenario: ".
    for name in (str(tmp_path / "none.yaml"), "rb9"):
        with pytest.raises(ValueError) as e:
            safeprio.Scenario(name)
        assert "scenario: " + str(e.value) == cli_error("simulate", name, "--params", "0")
    assert "nor a bundled scenarios name" in str(e.value)


def test_data_dir_override(tmp_path, monkeypatch):
    monkeypatch.setenv("SAFEPRIO_DATA_DIR", str(tmp_path / "nowhere"))
    with pytest.raises(ValueError, match="SAFEPRIO_DATA_DIR='.*nowhere' is not a directory"):
        safeprio.Scenario("rb1")
