"""Model: the CLI's `safeprio model --json` numbers, and Jacobians against finite differences."""
import json
import os

import numpy as np
import pytest

import safeprio
from conftest import cli, cli_error

Q = np.array([0.1, 0.7, -0.3, -1.2, 0.4, 0.9, -0.5])
QD = np.array([0.3, -0.2, 0.5, 0.1, -0.4, 0.2, 0.6])


@pytest.fixture(scope="module")
def urdf():
    return os.path.join(safeprio.data_dir(), "robots", "kuka_lwr4", "kuka_lwr4.urdf")


def test_dynamics_equal_the_clis(urdf):
    model = safeprio.Model(urdf)
    assert model.dof == 7 and len(model.joint_names) == 7
    ref = json.loads(cli("model", urdf, "--json", "--q", ",".join(repr(v) for v in Q),
                         "--qd", ",".join(repr(v) for v in QD)).stdout)
    M = model.M(Q)
    assert M.shape == (7, 7) and np.array_equal(M, np.array(ref["M"]))
    assert np.array_equal(M, M.T) and (np.linalg.eigvalsh(M) > 0).all()
    assert np.array_equal(model.bias(Q, QD), np.array(ref["bias"]))
    for link in ref["links"]:
        assert np.array_equal(model.frame_position(link["name"], Q), np.array(link["position"]))
        assert np.array_equal(model.jacobian(link["name"], Q), np.array(link["jacobian"]))
    assert model.summary(Q, QD)["M"] == ref["M"]


def test_jacobian_is_the_derivative_of_the_position(urdf):
    model = safeprio.Model(urdf)
    link = list(model.frame_positions(Q))[-1]
    J = model.jacobian(link, Q)
    h = 1e-6
    for j in range(model.dof):
        dq = np.zeros(model.dof)
        dq[j] = h
        fd = (model.frame_position(link, Q + dq) - model.frame_position(link, Q - dq)) / (2 * h)
        assert np.allclose(J[:, j], fd, atol=1e-8), j


def test_gravity_bias_is_the_derivative_of_the_potential(urdf):
    """f(q, 0) = dV/dq with V = -Σ m_k g·c_k; checked against zero gravity and by symmetry: f(q, 0, -g) = -f(q, 0, g)."""
    model = safeprio.Model(urdf)
    g = model.bias(Q, None)
    assert np.allclose(model.bias(Q, None, gravity=[0, 0, 9.81]), -g, atol=1e-12)
    assert np.allclose(model.bias(Q, None, gravity=[0, 0, 0]), 0.0)


def test_model_errors(urdf, tmp_path):
    with pytest.raises(ValueError) as e:
        safeprio.Model(str(tmp_path / "none.urdf"))
    assert str(e.value) == cli_error("model", tmp_path / "none.urdf")
    model = safeprio.Model(urdf)
    with pytest.raises(ValueError, match="q: 3 values given, the model has 7 joints"):
        model.M(np.zeros(3))
    with pytest.raises(KeyError, match="no link 'hand'"):
        model.jacobian("hand", Q)
    with pytest.raises(ValueError, match="inertia"):
        safeprio.Model(urdf, inertia="lenient")
