# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The benchmark: its baselines' maths and its own pieces on tiny cases (no timing asserts)."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from bipedplan_ros.tools.bench.baselines.gait import lip_step, walk_gait
from bipedplan_ros.tools.bench.baselines.preview import preview_gains, track

OMEGA = math.sqrt(9.81 / 0.8)


def test_lip_step_solves_the_pendulum_equation() -> None:
    """lip_step matches the closed form x(t) = p + (x0 - p) cosh + v0 sinh / omega."""
    x, v = lip_step(OMEGA, np.array([0.03]), np.array([0.2]), np.array([0.01]), 0.3)
    c, s = math.cosh(OMEGA * 0.3), math.sinh(OMEGA * 0.3)
    assert x[0] == pytest.approx(0.01 + 0.02 * c + 0.2 * s / OMEGA, abs=1e-12)
    assert v[0] == pytest.approx(0.02 * OMEGA * s + 0.2 * c, abs=1e-12)


def test_gait_support_switches_at_touchdowns() -> None:
    """The walk's support centre is the foothold between touchdowns, between feet at rest."""
    gait = walk_gait(4, 0.2, 0.2, 0.5, 1.0)
    centre, lower, upper = gait.support(np.array([0.2, 0.7, 1.2, 10.0]))
    np.testing.assert_allclose(centre, [[0.0, 0.0], [0.0, -0.1], [0.2, 0.1], [0.6, 0.0]])
    assert np.all(lower <= centre) and np.all(centre <= upper)


def servo_system(gains) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Katayama's augmented servo system (A~, B~, Q~, R) of the cart-table of ``gains``.

    The state is (sum of ZMP errors, c, c', c''); e_{k+1} = e_k + c A dx + c B du.
    """
    a, b, c = gains.a, gains.b, gains.c
    at = np.zeros((4, 4))
    at[0, 0] = 1.0
    at[0, 1:] = c @ a
    at[1:, 1:] = a
    bt = np.concatenate([[c @ b], b]).reshape(4, 1)
    q = np.zeros((4, 4))
    q[0, 0] = 1.0
    return at, bt, q, 1e-6


def test_preview_gains_satisfy_the_riccati_equation() -> None:
    """The gains are those of the solution of the discrete Riccati equation.

    P by value iteration of the Riccati recursion from Q (not scipy's solver): its residual
    in P = A'PA - A'PB (R + B'PB)^-1 B'PA + Q is at rounding level, (G_i, G_x) = (R +
    B'PB)^-1 B'PA to 1e-9, the closed loop A - BK is stable, and the preview gains follow
    Katayama's G_d(1) = -G_i, G_d(j) = (R + B'PB)^-1 B'X_j with X_1 = -(A - BK)' P I,
    X_{j+1} = (A - BK)' X_j, and decay.
    """
    gains = preview_gains(0.005, 1.6)
    at, bt, q, r = servo_system(gains)
    p = q.copy()
    for _ in range(20000):
        s = r + (bt.T @ p @ bt).item()
        step = at.T @ p @ at - (at.T @ p @ bt) @ (bt.T @ p @ at) / s + q
        converged = np.abs(step - p).max() <= 1e-13 * np.abs(step).max()
        p = step
        if converged:
            break
    assert converged
    s = r + (bt.T @ p @ bt).item()
    residual = at.T @ p @ at - (at.T @ p @ bt) @ (bt.T @ p @ at) / s + q - p
    assert np.abs(residual).max() < 1e-12 * np.abs(p).max()
    k = (bt.T @ p @ at).ravel() / s
    np.testing.assert_allclose(k, np.r_[gains.g_i, gains.g_x], rtol=1e-9)
    closed = at - bt @ k.reshape(1, 4)
    assert np.abs(np.linalg.eigvals(closed)).max() < 1.0
    assert gains.g_d.size == 320
    assert gains.g_d[0] == pytest.approx(-gains.g_i, rel=1e-12)
    x = -closed.T @ p @ np.array([1.0, 0.0, 0.0, 0.0])
    want = [(bt.T @ np.linalg.matrix_power(closed.T, j - 1) @ x).item() / s
            for j in range(1, 320)]
    np.testing.assert_allclose(gains.g_d[1:], want, rtol=1e-8, atol=1e-12 * abs(want[0]))
    assert abs(gains.g_d[-1]) < 0.02 * abs(gains.g_d).max()


def test_preview_control_tracks_a_zmp_step() -> None:
    """Preview control's ZMP follows a 0.1 m step within 1 mm from 0.3 s after it on."""
    gains = preview_gains(0.005, 1.6)
    reference = np.r_[np.zeros(400), 0.1 * np.ones(1000)]
    out = track(gains, reference)
    assert np.max(np.abs(out['zmp'][460:] - 0.1)) < 1e-3
    assert np.max(np.abs(out['zmp'][:340])) < 2e-3      # anticipation starts late
    assert out['com'][-1] == pytest.approx(0.1, abs=1e-4)


def test_preview_control_clipped_zmp_stays_in_the_foot() -> None:
    """With the ZMP clipped to +-0.1 m, a small push is absorbed with the ZMP in the foot."""
    gains = preview_gains(0.005, 1.6)
    n = 1200 + gains.g_d.size + 1
    out = track(gains, np.zeros(n), -0.1 * np.ones(n), 0.1 * np.ones(n), pushes={0: 0.1})
    assert np.max(np.abs(out['zmp'])) <= 0.1 + 1e-12
    assert abs(out['velocity'][-1]) < 1e-3 and abs(out['com'][-1]) < 1e-3


def test_mpc_in_place_update_matches_a_rebuild() -> None:
    """The in-place MPC (e re-stacked) gives the rebuilt MPC's jerks after the bounds move."""
    pytest.importorskip('qpmpc')
    pytest.importorskip('quadprog')
    from bipedplan_ros.tools.bench.baselines.lipm_mpc import LipmMpc

    gait = walk_gait(4, 0.2, 0.2, 0.5, 1.0, 0.1)
    state = np.array([0.02, 0.1, 0.0])
    inplace = LipmMpc(gait, 0, OMEGA, solver='quadprog', mode='inplace')
    inplace.solve(0.0, state)
    for t in (0.6, 1.3):              # the support moved under the horizon
        rebuilt = LipmMpc(gait, 0, OMEGA, solver='quadprog', mode='rebuild').solve(t, state)
        np.testing.assert_allclose(inplace.solve(t, state), rebuilt, atol=1e-8)


def test_mpc_keeps_the_predicted_zmp_in_the_support() -> None:
    """Every constrained sample of the MPC's predicted ZMP lies in the fixed support."""
    pytest.importorskip('qpmpc')
    pytest.importorskip('quadprog')
    from bipedplan_ros.tools.bench.baselines.lipm_mpc import LipmMpc

    gait = walk_gait(4, 0.2, 0.2, 0.5, 1.0, 0.1)
    mpc = LipmMpc(gait, 0, OMEGA, solver='quadprog', mode='rebuild')
    t, state = 1.1, np.array([0.15, 0.35, 0.0])
    zmp = mpc.predicted_zmp(state, mpc.solve(t, state))
    _, lower, upper = gait.support(t + mpc.offsets)
    assert np.all(zmp[1:] >= lower[1:, 0] - 1e-6) and np.all(zmp[1:] <= upper[1:, 0] + 1e-6)


def test_placo_walks_on_the_box_biped() -> None:
    """placo loads the box biped's URDF and its planned ZMP reaches each footstep."""
    pytest.importorskip('placo')
    from bipedplan_ros.tools.bench.baselines.placo_wpg import PlacoWalk

    walk = PlacoWalk(steps=4)
    assert {'trunk', 'left_foot', 'right_foot', 'left_hip_yaw'} <= set(
        walk.robot.frame_names())
    traj = walk.plan()
    t = 1.25                          # mid single support of the first step
    support = traj.get_support(t)
    zmp = traj.get_p_world_ZMP(t, walk.omega)[:2]
    assert not traj.support_is_both(t)
    assert np.linalg.norm(zmp - support.frame()[:2, 3]) < 0.02


# ------------------------------------------------------------------ the bench package
def test_bounded_com_solves_the_lip_equation() -> None:
    """bounded_com's CoM satisfies the LIP equation and stays bounded.

    c'' = omega^2 (c - p) by finite differences, for a ZMP ramp held at both ends.
    """
    from bipedplan_ros.tools.bench.settings import OMEGA
    from bipedplan_ros.tools.bench.tracking import bounded_com

    dt = 0.001
    t = dt * np.arange(4000)
    zmp = np.clip((t - 1.5) / 1.0, 0.0, 1.0) * 0.2
    com = bounded_com(zmp, dt)
    acc = (com[2:] - 2.0 * com[1:-1] + com[:-2]) / dt ** 2
    residual = acc - OMEGA ** 2 * (com[1:-1] - zmp[1:-1])
    assert np.max(np.abs(residual[100:-100])) < 1e-3
    assert np.all(com >= -1e-12) and np.all(com <= 0.2 + 1e-12)
    assert com[0] == pytest.approx(0.0, abs=1e-3) and com[-1] == pytest.approx(0.2, abs=1e-3)


def test_push_bounds_follow_the_capture_point_closed_form() -> None:
    """push_bounds: omega l_max e^(-omega t1) / (1 - e^(-omega T)), larger with early touchdowns.

    Also the ankle bound omega times half the planner's foot.
    """
    from bipedplan_ros.core.constants import FOOT_LENGTH
    from bipedplan_ros.tools.bench.push import push_bounds
    from bipedplan_ros.tools.bench.settings import MAX_STEP, OMEGA, STEP_DURATION

    bounds = push_bounds(0.5)
    t_1 = 0.5 * STEP_DURATION
    assert bounds['t1_s'] == pytest.approx(t_1)
    assert bounds['fixed_timing'] == pytest.approx(
        OMEGA * MAX_STEP * math.exp(-OMEGA * t_1) / (1.0 - math.exp(-OMEGA * STEP_DURATION)))
    assert bounds['timing_adapted'] > bounds['fixed_timing']
    assert bounds['ankle'] == pytest.approx(OMEGA * 0.5 * FOOT_LENGTH)


def test_baselines_use_the_planners_foot() -> None:
    """The baselines' support is the planner's foot (one definition in core.constants)."""
    from bipedplan_ros.core import constants
    from bipedplan_ros.tools.bench.baselines import gait

    assert (gait.FOOT_LENGTH, gait.FOOT_WIDTH) == (constants.FOOT_LENGTH, constants.FOOT_WIDTH)
    _, lower, upper = walk_gait(2, 0.2, 0.2, 0.5, 1.0).support(np.array([1.2]))
    np.testing.assert_allclose(upper - lower, [[constants.FOOT_LENGTH, constants.FOOT_WIDTH]])


def test_node_latency_figures_are_read_back_from_the_process(tmp_path) -> None:
    """The node benchmark's rows reach the bench through the JSON its process writes.

    What ``--json`` writes is what :func:`run_measurement` returns; a process that writes
    nothing gives an error naming it, not rows.
    """
    from bipedplan_ros.tools.bench.measured import run_measurement, write_figures
    from bipedplan_ros.tools.bench.node_latency import figure_rows

    row = {'states': 2500, 'answered': 0.998, 'p50': 1.01, 'p90': 1.2, 'p99': 1.46, 'max': 3.1}
    results = {('planner', 500.0): row, ('floor', 500.0): dict(row, p50=0.87)}
    write_figures(str(tmp_path / 'rows.json'), {'rows': figure_rows(results)})
    rows = json.loads((tmp_path / 'rows.json').read_text())['rows']
    assert [(r['node'], r['rate_hz'], r['states']) for r in rows] == [
        ('planner', 500.0, 2500), ('floor', 500.0, 2500)]
    assert rows[0]['answered'] == pytest.approx(0.998)
    assert rows[1]['p50_ms'] == pytest.approx(0.87) and rows[0]['max_ms'] == pytest.approx(3.1)
    silent = run_measurement('json.tool', ['--help'], 60, 'a silent process')
    assert 'rows' not in silent and 'wrote no figures' in silent['error']


def test_complete_plans_counts_the_four_references_per_stamp() -> None:
    """A state's plan is complete at the fourth reference with its stamp, not before."""
    import struct

    from bipedplan_ros.tools.bench.references import CompletePlans, REFERENCES

    def reference(sec: int, nanosec: int) -> bytes:
        # CDR little-endian encapsulation header, then the header stamp.
        return b'\x00\x01\x00\x00' + struct.pack('<iI', sec, nanosec) + b'\x00' * 8

    plans = CompletePlans(None)
    stamps = [plans.add(reference(3, 5)) for _ in REFERENCES]
    assert stamps[:-1] == [None] * (len(REFERENCES) - 1)
    assert stamps[-1] == 3 * 1_000_000_000 + 5 and not plans.pending


def test_report_rows_say_what_was_not_measured() -> None:
    """The table keeps a row per measure when a measure failed or was skipped."""
    from bipedplan_ros.tools.bench.report import render, table_rows

    rows = table_rows({'timing': {'placo replan': {'error': 'ImportError: no placo'}},
                       'node': {'error': 'skipped in --quick'},
                       'memory': {'error': 'skipped (--memory-minutes 0)'}})
    assert [r[0] for r in rows] == ['1 CPU/replan', '4 node', '5 memory']
    assert 'not measured: ImportError: no placo' in rows[0][3]
    text = render(rows)
    assert text.splitlines()[0] == '| measure | method | settings | figure | ratio |'
    assert 'skipped in --quick' in text


def test_state_publisher_sways_then_walks_on() -> None:
    """The memory load's CoM sways over the feet, then moves on at its walking speed."""
    from types import SimpleNamespace as Ns

    from bipedplan_ros.tools.bench.state_publisher import sway, WALK_SPEED, WALK_START

    msg = Ns(pose=Ns(pose=Ns(position=Ns(x=0.0, y=0.0))), twist=Ns(twist=Ns(linear=Ns())))
    sway(msg, 0.25)
    assert msg.pose.pose.position.x == 0.0 and msg.twist.twist.linear.x == 0.0
    assert msg.pose.pose.position.y == pytest.approx(0.03)
    sway(msg, WALK_START + 2.0)
    assert msg.pose.pose.position.x == pytest.approx(2.0 * WALK_SPEED)
    assert msg.twist.twist.linear.x == WALK_SPEED


def test_bench_programs_run_as_modules_of_the_package() -> None:
    """The node benchmark and the state publisher are modules of the installed package.

    They run as ``python -m``, and no bench module points at the source checkout.
    """
    import subprocess
    import sys

    import bipedplan_ros.tools.bench as bench

    out = subprocess.run([sys.executable, '-m', 'bipedplan_ros.tools.bench.node_latency',
                          '--help'], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and '--rates' in out.stdout
    for path in Path(bench.__file__).parent.rglob('*.py'):
        text = path.read_text()
        assert 'REPO' not in text and "'test'" not in text, path
