"""FK and position Jacobians of the presets and the IRB140 URDF: batch against single against KDL,
and finite differences."""
from importlib import resources

import numpy as np
import pytest

import pathopt

URDF = str(resources.files("pathopt").joinpath("data", "irb140.urdf"))
PRESETS = ["irb140", "irb140-paper", "irb120", "ur5e", "kr6-r900", URDF]


def random_q(robot, n, seed):
    rng = np.random.default_rng(seed)
    lower, upper = np.asarray(robot.lower), np.asarray(robot.upper)
    return lower + rng.random((n, robot.dof)) * (upper - lower)


@pytest.mark.parametrize("name", PRESETS)
def test_fk_batch_equals_single_equals_kdl(name):
    robot = pathopt.robot(name)
    Q = random_q(robot, 200, seed=3)
    batch = robot.tcp_positions(Q)
    assert batch.shape == (200, 3)
    single = np.array([robot.tcp_position(q) for q in Q])
    kdl_batch = robot.tcp_positions_kdl(Q)
    kdl_single = np.array([robot.tcp_position_kdl(q) for q in Q])
    np.testing.assert_allclose(batch, single, rtol=0, atol=1e-15)
    np.testing.assert_allclose(batch, kdl_batch, rtol=0, atol=1e-12)
    np.testing.assert_allclose(kdl_batch, kdl_single, rtol=0, atol=0)
    assert np.ptp(batch, axis=0).min() > 0.1  # the samples really move the TCP


def test_irb140_home_pose_is_abb_tool0():
    # CONVENTIONS.md: the real IRB140's tool0 at q = 0 is (0.515, 0, 0.712) m; the standard-DH
    # reading of Table 2 puts it at (0.445, -0.430, 0.352) m.
    np.testing.assert_allclose(pathopt.robot("irb140").tcp_position(np.zeros(6)), [0.515, 0, 0.712], atol=1e-15)
    np.testing.assert_allclose(pathopt.robot("irb140-paper").tcp_position(np.zeros(6)), [0.445, -0.430, 0.352],
                               atol=1e-15)


@pytest.mark.parametrize("name", PRESETS)
def test_jacobian_batch_shape_and_single_and_kdl(name):
    robot = pathopt.robot(name)
    Q = random_q(robot, 50, seed=5)
    P, J = robot.position_jacobians(Q)
    assert P.shape == (50, 3)
    assert J.shape == (50, 3, robot.dof)
    np.testing.assert_allclose(P, robot.tcp_positions(Q), atol=1e-15)
    for q, Jq in zip(Q, J):
        np.testing.assert_allclose(Jq, robot.position_jacobian(q), rtol=0, atol=1e-15)
        np.testing.assert_allclose(Jq, robot.position_jacobian_kdl(q), rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", PRESETS)
def test_jacobian_against_central_differences(name):
    robot = pathopt.robot(name)
    Q = random_q(robot, 20, seed=7)
    _, J = robot.position_jacobians(Q)
    h = 1e-6
    for q, Jq in zip(Q, J):
        steps = np.eye(robot.dof) * h
        fd = (robot.tcp_positions(q + steps) - robot.tcp_positions(q - steps)).T / (2 * h)
        np.testing.assert_allclose(Jq, fd, rtol=0, atol=1e-8)
    # joint 6 turns about the tool axis: it never moves the TCP
    np.testing.assert_allclose(J[:, :, 5], 0.0, atol=1e-15)


def test_bench_fk_agrees_with_kdl():
    r = pathopt.bench_fk(pathopt.robot("irb140"), samples=2000, repeats=1)
    assert r.items == 2000
    assert r.fast_ns > 0 and r.baseline_ns > 0
    assert r.ratio == pytest.approx(r.baseline_ns / r.fast_ns)
    assert r.max_abs_diff < 1e-12
