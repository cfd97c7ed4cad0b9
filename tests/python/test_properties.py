"""Property-based tests (hypothesis) of the Python API on random target sets, densities, node
counts, DH tables and URDF chains: invariants that must hold for every input, not just the paper's set."""
import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pathopt
from pathopt import _core

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def dh_robot(draw):
    n = draw(st.integers(1, 7))
    conv = draw(st.sampled_from([pathopt.DhConvention.Standard, pathopt.DhConvention.Modified]))
    length = st.floats(-0.6, 0.6, allow_nan=False)
    angle = st.one_of(st.sampled_from([0.0, np.pi / 2, -np.pi / 2, np.pi]), st.floats(-np.pi, np.pi))
    joints = [pathopt.DhJoint(draw(length), draw(angle), draw(length), draw(angle)) for _ in range(n)]
    return pathopt.Robot("random", conv, joints, np.full(n, -np.pi), np.full(n, np.pi))


@st.composite
def urdf_robot(draw):
    """A random serial URDF: 1..7 revolute joints with random origins, rpy (quarter turns or any)
    and axes (+-x/y/z or any), fixed joints in between, a tool0 off the last axis."""
    n = draw(st.integers(1, 7))
    length = st.floats(-0.5, 0.5, allow_nan=False)
    angle = st.one_of(st.sampled_from([0.0, np.pi / 2, -np.pi / 2, np.pi]), st.floats(-np.pi, np.pi))
    axis = st.one_of(st.sampled_from([(1, 0, 0), (0, 1, 0), (0, 0, 1), (-1, 0, 0), (0, -1, 0), (0, 0, -1)]),
                     st.tuples(length, length, st.floats(0.1, 1.0)))

    def origin():
        return (f'<origin xyz="{draw(length)!r} {draw(length)!r} {draw(length)!r}" '
                f'rpy="{draw(angle)!r} {draw(angle)!r} {draw(angle)!r}"/>')

    parts, parent = ['<robot name="random">', '<link name="base_link"/>'], "base_link"
    for j in range(n):
        if draw(st.booleans()):
            parts += [f'<link name="f{j}"/>', f'<joint name="fixed{j}" type="fixed"><parent link="{parent}"/>'
                      f'<child link="f{j}"/>{origin()}</joint>']
            parent = f"f{j}"
        ax = draw(axis)
        parts += [f'<link name="l{j}"/>', f'<joint name="j{j}" type="revolute"><parent link="{parent}"/>'
                  f'<child link="l{j}"/>{origin()}<axis xyz="{ax[0]!r} {ax[1]!r} {ax[2]!r}"/>'
                  f'<limit lower="-3.1" upper="3.1" velocity="2" effort="0"/></joint>']
        parent = f"l{j}"
    parts += ['<link name="tool0"/>', f'<joint name="to_tool0" type="fixed"><parent link="{parent}"/>'
              f'<child link="tool0"/><origin xyz="0.05 0.02 0.1" rpy="0 1.5707963267948966 0"/></joint>', "</robot>"]
    return pathopt.Robot.from_urdf_string("\n".join(parts), "random.urdf")


@st.composite
def robot_and_targets(draw, min_targets=2, max_targets=7):
    robot = draw(st.one_of(dh_robot(), urdf_robot()))
    N = draw(st.integers(min_targets, max_targets))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi * 0.9, np.pi * 0.9, size=(N, robot.dof))
    return robot, q


@SETTINGS
@given(robot_and_targets(min_targets=3), st.sampled_from(["linear", "cubic", "quintic", "clamped"]))
def test_every_spline_passes_through_its_targets(rt, kind):
    _, q = rt
    s = pathopt.JointSpline(pathopt.parse_interpolation(kind), q)
    got = s.evaluate(np.arange(len(q), dtype=float))
    np.testing.assert_allclose(got, q, atol=1e-9 * (1 + np.abs(q).max()))


@SETTINGS
@given(robot_and_targets(), st.integers(1, 60), st.sampled_from(["linear", "cubic", "clamped"]))
def test_length_never_below_the_straight_line_bound(rt, density, kind):
    robot, q = rt
    s = pathopt.JointSpline(pathopt.parse_interpolation(kind), q)
    L = pathopt.path_length(robot, s, density)
    bound = pathopt.straight_line_bound(robot, q)
    assert np.all(L.segments >= bound.segments - 1e-12)
    assert abs(L.segments.sum() - L.total) < 1e-12


@SETTINGS
@given(robot_and_targets(max_targets=5))
def test_fast_fk_agrees_with_kdl(rt):
    robot, q = rt
    np.testing.assert_allclose(robot.tcp_positions(q), robot.tcp_positions_kdl(q), atol=1e-12)


@SETTINGS
@given(urdf_robot(), st.integers(0, 2**31 - 1))
def test_urdf_fk_and_jacobians_agree_with_kdl(robot, seed):
    q = np.random.default_rng(seed).uniform(-3.1, 3.1, size=(20, robot.dof))
    np.testing.assert_allclose(robot.tcp_positions(q), robot.tcp_positions_kdl(q), rtol=0, atol=1e-12)
    P, J = robot.position_jacobians(q)
    for qi, Ji in zip(q, J):
        np.testing.assert_allclose(Ji, robot.position_jacobian_kdl(qi), rtol=0, atol=1e-12)


@SETTINGS
@given(robot_and_targets(max_targets=4), st.integers(1, 4), st.integers(2, 12),
       st.sampled_from(["anneal", "nlopt:LD_LBFGS", "nlopt:LN_BOBYQA"]), st.integers(0, 1000))
def test_no_optimiser_returns_worse_than_its_start_and_same_seed_same_bits(rt, nodes, density, method, seed):
    robot, q = rt
    po = _core.ProblemOptions()
    po.nodes, po.density = nodes, density
    po.w_limits = 100.0
    p = _core.Problem(robot, q, po)
    o = _core.OptimizerOptions()
    o.method, o.seed, o.iterations, o.maxeval = method, seed, 15, 60
    a = _core.optimize(p, o)
    assert a.best.J <= a.initial.J + 1e-12
    b = _core.optimize(p, o)
    assert a.x.tobytes() == b.x.tobytes()
    # nodes stay in the box the optimisers are given
    assert np.all(a.x >= p.lower_bounds() - 1e-12) and np.all(a.x <= p.upper_bounds() + 1e-12)


@SETTINGS
@given(robot_and_targets(max_targets=4), st.integers(1, 4), st.integers(2, 10))
def test_reported_violation_matches_the_samples(rt, nodes, density):
    robot, q = rt
    po = _core.ProblemOptions()
    po.nodes, po.density = nodes, density
    p = _core.Problem(robot, q, po)
    rng = np.random.default_rng(nodes * 100 + density)
    x = p.initial_nodes() + rng.normal(0, 0.8, p.num_variables)
    ev = p.evaluate(x)
    Q, _, _ = p.samples(x)
    excess = np.maximum(Q - np.asarray(robot.upper), np.asarray(robot.lower) - Q).max()
    assert abs(max(excess, 0.0) - ev.max_violation) < 1e-12
    # a result that claims to be inside the limits is inside on every sample
    if ev.max_violation == 0.0:
        assert np.all(Q <= np.asarray(robot.upper)) and np.all(Q >= np.asarray(robot.lower))
