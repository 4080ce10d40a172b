# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The robustness and tail sections of the benchmark on tiny cases (no timing asserts)."""

from __future__ import annotations

import gc

import numpy as np
import pytest

from bipedplan_ros.tools.bench import closed_loops, robustness, tail
from bipedplan_ros.tools.bench.closed_loops import (drive, GOAL, InFlight, OMEGA, Outcome,
                                                    PreviewMethod, ROBOT_DT, ZmpCommand)
from bipedplan_ros.tools.bench.robustness import AXES, frontier
from bipedplan_ros.tools.robot import Imperfections, LipRobot


def test_frontier_scans_the_grid_then_bisects_at_the_first_failure() -> None:
    """A threshold at 0.37 is found between the last passing and the first failing value."""
    seen = []

    def passes(value: float) -> bool:
        seen.append(value)
        return value <= 0.37

    found = frontier(passes, np.linspace(0.0, 1.0, 11), 3)
    assert 0.3 <= found['value'] <= 0.37 < found['failure'] <= 0.4
    assert found['failure'] - found['value'] == pytest.approx(0.1 / 8)
    assert not found['beyond'] and max(seen) == pytest.approx(0.4)   # stops at the failure


def test_frontier_of_a_whole_range_and_of_a_failing_ideal() -> None:
    """Everything passing gives the range's end (beyond); an ideal failure gives None."""
    assert frontier(lambda v: True, (1.0, 0.9, 0.8), 2) == {'value': 0.8, 'failure': None,
                                                            'beyond': True}
    assert frontier(lambda v: False, (0.0, 0.5), 2)['value'] is None


def test_axes_start_at_the_ideal_robot_and_reach_the_issue_ranges() -> None:
    """Every axis' grid starts at the ideal robot and ends at the issue's range.

    Delays are on the robot's period; noise has 10x its position sigma in m/s; the
    combined axis ends at every range's end.
    """
    by_key = {axis.key: axis for axis in AXES}
    for axis in AXES:
        for grid in (axis.full, axis.quick):
            ideal = axis.imperfections(grid[0], 1)
            assert ideal.describe() == 'ideal'
    assert by_key['delay'].imperfections(0.0131, 0).delay == pytest.approx(0.014)
    noisy = by_key['noise'].imperfections(0.005, 2)
    assert (noisy.position_noise, noisy.velocity_noise, noisy.seed) == (0.005, 0.05, 2)
    worst = by_key['combined'].imperfections(1.0, 3)
    assert (worst.omega_ratio, worst.delay, worst.lag, worst.position_noise) == pytest.approx(
        (1.2, 0.1, 0.1, 0.005))
    assert by_key['omega_low'].full[-1] == pytest.approx(0.8)
    assert by_key['omega_high'].full[-1] == pytest.approx(1.2)


def test_sweep_shares_the_ideal_walk_and_needs_every_seed(monkeypatch) -> None:
    """One method's sweep runs the ideal walk once and needs every seed.

    A noise level passes only if every seed's walk does; the push axis scales the push;
    the failure's reason is reported.
    """
    calls = []

    def fake_drive(method, imperfections, duration, pushes) -> Outcome:
        calls.append((imperfections, pushes))
        fails = imperfections.lag > 0.03 or (imperfections.position_noise > 0.002
                                             and imperfections.seed == 3)
        fails = fails or pushes[0][1][0] > 0.45
        return Outcome(not fails, False, 'fake failure' if fails else '', 0.0, 0.0)

    monkeypatch.setattr(robustness, 'drive', fake_drive)
    monkeypatch.setitem(robustness.METHODS, 'fake', lambda delay, compensate: None)
    out = robustness.sweep_method('fake', quick=False)
    assert out['lag']['value'] == pytest.approx(0.03, abs=0.0025)
    assert out['lag']['why'] == 'fake failure'
    assert out['noise']['value'] == pytest.approx(0.002, abs=1.3e-4)
    assert out['delay']['beyond'] and out['omega_low']['beyond']
    assert out['push']['value'] == pytest.approx(0.45) and out['push']['failure'] > 0.45
    assert sum(1 for imp, pushes in calls if imp.describe() == 'ideal'
               and pushes == (closed_loops.PUSH,)) == 1
    assert len(calls) == out['walks']
    assert 'fake' in robustness.frontier_table({'methods': {'fake': out}})


def test_in_flight_prediction_is_where_the_delayed_robot_acts_from() -> None:
    """Predicting over the commands in flight gives where a delayed robot will act from.

    That is the state the delayed LIP robot has when the command sent now starts to act.
    """
    steps = 5
    robot = LipRobot(OMEGA, ROBOT_DT, Imperfections(delay=steps * ROBOT_DT))
    robot.position, robot.velocity = np.array([0.01, -0.02]), np.array([0.1, 0.05])
    in_flight = InFlight(steps, ROBOT_DT, np.zeros(2))
    support = lambda t: (np.full(2, -1.0), np.full(2, 1.0))  # noqa: E731
    commands = [np.array([0.01 * k, -0.005 * k]) for k in range(1, 12)]
    for zmp in commands[:steps + 1]:
        robot.step(ZmpCommand(zmp, support))
        in_flight.add(zmp)
    # The robot applied the first command so far; the next five are in flight.
    predicted = in_flight.predict(robot.position.copy(), robot.velocity.copy())
    for zmp in commands[steps + 1:2 * steps + 1]:
        robot.step(ZmpCommand(zmp, support))
    np.testing.assert_allclose(robot.position, predicted[0], atol=1e-12)
    np.testing.assert_allclose(robot.velocity, predicted[1], atol=1e-12)


def test_a_baseline_command_is_clipped_into_the_support_when_applied() -> None:
    """A ZMP command outside the support is applied at the support's edge of that time."""
    command = ZmpCommand(np.array([0.5, -0.3]), lambda t: (np.array([t - 0.1, -0.05]),
                                                           np.array([t + 0.1, 0.05])))
    np.testing.assert_allclose(command.evaluate(np.array([0.0, 0.45]))['zmp'],
                               [[0.1, -0.05], [0.5, -0.05]])


def test_preview_control_walks_to_the_goal_and_compensating_the_delay_helps() -> None:
    """Preview control on the measured state ends on the goal; predicting the delay helps.

    With an ideal robot it ends on the goal; a 30 ms ZMP delay makes it diverge unless it
    predicts over the delay.
    """
    assert drive(PreviewMethod(), Imperfections()).success
    late = Imperfections(delay=0.03)
    assert drive(PreviewMethod(0.03), late).diverged
    assert drive(PreviewMethod(0.03, compensate=True), late).success


def test_the_mpc_loop_keeps_its_zmp_in_the_support_of_the_fixed_gait() -> None:
    """The MPC, fed the measured (noisy) state, commands ZMPs inside its gait's support."""
    pytest.importorskip('qpmpc')
    pytest.importorskip('quadprog')
    method = closed_loops.MpcMethod()
    sent = []
    original = method.send

    def record(zmp: np.ndarray, t: float) -> ZmpCommand:
        command = original(zmp, t)
        sent.append((t, command.zmp))
        return command

    method.send = record
    noisy = Imperfections(position_noise=0.002, velocity_noise=0.02, seed=4)
    outcome = drive(method, noisy, duration=0.6, timed=True)
    assert not outcome.diverged and len(outcome.cycle_ns) == len(sent) == 300
    for t, zmp in sent:
        lower, upper = method.gait.support(np.array([t]))[1:]
        assert np.all(zmp >= lower[0] - 1e-9) and np.all(zmp <= upper[0] + 1e-9)


def test_drive_judges_the_end_and_holds_a_stuck_robot() -> None:
    """A method that never walks ends off the goal; a stuck robot is not judged.

    Every cycle of the stuck robot is timed.
    """
    class Standing:
        def start(self, t, position, velocity) -> None:
            pass

        def command(self, t, position, velocity) -> ZmpCommand:
            return ZmpCommand(np.zeros(2), lambda t: (np.full(2, -1.0), np.full(2, 1.0)))

    off = drive(Standing(), duration=1.0, pushes=())
    assert not off.success and 'off the goal' in off.failure
    assert off.final_error == pytest.approx(np.linalg.norm(GOAL[:2]))
    stuck = drive(Standing(), duration=0.1, stuck=True, timed=True)
    assert stuck.success and len(stuck.cycle_ns) == 50


def test_tail_distribution_table_and_targets() -> None:
    """The tail's percentiles, its side-by-side table, the issue 14 verdicts, GC pauses."""
    row = tail.distribution(list(range(1, 101)))
    assert row['n'] == 100 and row['max_ms'] == pytest.approx(1e-4)
    assert row['p50_ms'] == pytest.approx(50.5e-6)
    fast = {'p50_ms': 0.03, 'p90_ms': 0.04, 'p99_ms': 0.05, 'max_ms': 0.3, 'n': 10,
            'walk': 'at rest on the goal', 'max_at_s': 1.25, 'gc': 'none', 'first_ms': 0.75}
    mpc = dict(fast, p50_ms=0.4)
    del mpc['first_ms']
    res = {'loops': {'ideal': {'bipedplan': fast, 'LIPM MPC': mpc}},
           'placo': {'error': 'no placo'}}
    text = tail.tail_table(res)
    assert '| ideal | bipedplan | 0.030 | 0.040 | 0.050 | 0.30 | 1.25 | 0.75 | none | 10 |' in text
    assert '| ideal | LIPM MPC | 0.400 | 0.040 | 0.050 | 0.30 | 1.25 | - | none | 10 |' in text
    assert 'placo | not measured' in text
    verdict = tail.tail_summary(res)[0]
    assert verdict.count('met') == 3 and 'MISSED' not in verdict
    assert "first replan after the goal (the walk begins: planner_node makes it in the goal's " \
        'callback) apart: 0.75 ms' in verdict
    pauses = tail.GcPauses()
    with pauses:
        assert pauses._record in gc.callbacks
    pauses.pauses = [(2, 80.25), (0, 1.5), (0, 2.0)]
    assert pauses.describe() == 'gen 0: 2 (max 2.0 ms), gen 2: 1 (max 80.2 ms)'


def test_tail_loop_reports_the_first_cycle_apart() -> None:
    """A loop's distribution is of the states after the walk began; the first cycle apart."""
    row = tail.time_loop('bipedplan', tail.SCENARIOS[0], duration=0.1)
    assert row['n'] == 49 and row['first_ms'] > 0.0
    assert row['max_at_s'] >= 0.002
    twice = tail.time_loop('bipedplan', tail.SCENARIOS[1], duration=0.1, repeats=2)
    assert twice['n'] == 49 and twice['runs'] == 2
    assert twice['max_ms'] <= twice['max_one_run_ms']


def test_tail_takes_each_cycles_smallest_over_the_runs() -> None:
    """A host's preemption counted in one run's cycle is not the method's cost (tail.smallest)."""
    assert tail.smallest([[5, 4000, 7], [6, 5, 9000]]) == [5, 5, 7]
    assert tail.smallest([[5, 4000, 7]]) == [5, 4000, 7]
    assert tail.smallest([[5, 6], [1, 2, 3]]) == [5, 6]       # (runs that differ: the first)
    assert tail.smallest([]) == []


def test_frontier_figure_is_written(tmp_path) -> None:
    """plot_frontier draws every axis for every method into a PNG."""
    found = {axis.key: {'value': axis.full[2], 'failure': axis.full[3], 'beyond': False}
             for axis in AXES}
    found['lag'] = {'value': None, 'failure': 0.0, 'beyond': False}
    path = tmp_path / 'frontier.png'
    robustness.plot_frontier({'methods': {'bipedplan': found, 'preview control': found}},
                             str(path))
    assert path.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_node_loop_rows_reach_the_bench_table() -> None:
    """The node loop's rows (as its process writes them) make the bench table's rows.

    The replay skips repeated states and the ZMP reference is interpolated at the robot's
    time (no ROS needed).
    """
    from bipedplan_ros.tools.bench import node_loop

    row = {'states': 2500, 'answered': 0.998, 'p50': 1.01, 'p90': 1.2, 'p99': 1.6,
           'max': 3.4, 'over_3ms': 2, 'robot': 'walked to x = 2.10 m',
           'in_node': {'state_delay': (0.2, 0.4, 2.9), 'response_time': (0.3, 0.7, 0.95)}}
    res = {'planner': row, 'floor': dict(row, p50=0.9, robot=None, in_node={}), 'log_dir': '/tmp',
           'rate_hz': 500.0, 'seconds': 5.0}
    rows = node_loop.figure_rows(res)
    text = node_loop.table(res)
    assert 'walked to x = 2.10 m' in text
    assert ('in planner (its /diagnostics, every state since it started): state delay p50 0.20 '
            'p99 0.40 max 2.90 ms, response p50 0.30 p99 0.70 max 0.95 ms') in text
    assert ('in floor (its /diagnostics, every state since it started): no /diagnostics from '
            'the node after the run') in text
    assert rows[0]['node_response_time_max_ms'] == 0.95
    assert 'node_state_delay_p50_ms' not in rows[1]
    assert [r['node'] for r in rows] == ['planner', 'floor']
    assert rows[0]['over_3ms'] == 2 and rows[0]['robot'] == 'walked to x = 2.10 m'
    bench_rows = node_loop.loop_rows({'rows': rows, 'rate_hz': 500.0, 'arguments': ''})
    assert '1.12x' in bench_rows[0][4] and 'waited > 3 ms' in bench_rows[1][3]
    assert 'in the node: response p99 0.70 max 0.95, state delay max 2.90' in bench_rows[0][3]
    replay = node_loop.Replayed([(0, np.zeros(2), np.zeros(2)),
                                 (2_000_000, np.ones(2), np.ones(2))], 10)
    assert replay(10)[0] == 10 and replay(1_000_010) is None and replay(2_000_010)[0] == \
        2_000_010
    zmp = node_loop.PathZmp(np.array([0.0, 0.04]), np.array([[0.0, 0.0], [0.04, -0.02]]))
    np.testing.assert_allclose(zmp.evaluate(np.array([0.01, 1.0]))['zmp'],
                               [[0.01, -0.005], [0.04, -0.02]])


def test_node_loop_pools_its_pairs() -> None:
    """node_loop --pairs N: the rows are every pair's states pooled, each pair's ratios printed.

    (One planner run and one floor run half a minute apart may compare two machine speeds.)
    """
    from bipedplan_ros.tools.bench import node_loop

    fast, slow = np.array([0.8, 0.9, 1.0, 3.5]), np.array([1.6, 1.8, 2.0])
    row = node_loop.pooled([(5, fast), (3, slow)])
    assert row['states'] == 8 and row['answered'] == 7 / 8 and row['over_3ms'] == 1
    assert row['p50'] == np.percentile(np.concatenate([fast, slow]), 50) and row['max'] == 3.5
    pair = {'states': 10, 'answered': 1.0, 'p50': 1.0, 'p90': 1.1, 'p99': 2.0, 'max': 2.5,
            'over_3ms': 0}
    res = {'planner': dict(pair, robot='walked'), 'floor': pair, 'log_dir': '/tmp',
           'rate_hz': 500.0, 'seconds': 5.0,
           'pairs': [{'planner': dict(pair, p50=1.2), 'floor': pair},
                     {'planner': dict(pair, p99=3.0), 'floor': pair}]}
    text = node_loop.table(res)
    assert 'x 2 pairs (pooled)' in text
    assert node_loop.worst_in_node([{'state_delay': (1, 5, 9), 'response_time': (2, 2, 2)},
                                    {'state_delay': (2, 3, 4), 'response_time': (1, 3, 1)}]) == \
        {'state_delay': (2, 5, 9), 'response_time': (2, 3, 2)}
    assert node_loop.worst_in_node([{'state_delay': (1, 5, 9), 'response_time': (2, 2, 2)},
                                    {}]) == {}
    assert 'each pair, planner / floor: p50 1.20x p99 1.00x, p50 1.00x p99 1.50x' in text


def test_node_loop_runs_the_planner_and_its_floor_side_by_side(tmp_path) -> None:
    """``node_loop`` end to end (real nodes, DDS): both nodes answer, the robot walks.

    Each row carries what its node reported of its own part (no timing asserts: only that
    the figures are there and ordered).
    """
    import json
    import subprocess
    import sys

    out = tmp_path / 'loop.json'
    done = subprocess.run([sys.executable, '-m', 'bipedplan_ros.tools.bench.node_loop',
                           '--seconds', '1', '--pairs', '1', '--json', str(out)],
                          capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stdout + done.stderr
    assert 'the floor beside the planner, taking turns state by state' in done.stdout
    planner, floor = json.loads(out.read_text())['rows']
    assert (planner['node'], floor['node']) == ('planner', 'floor')
    assert 'walked to x' in planner['robot'], planner
    for row in (planner, floor):
        assert row['states'] > 300 and row['answered'] > 0.5, row
        for kind in ('state_delay', 'response_time'):
            p50, p99, worst = (row[f'node_{kind}_{q}_ms'] for q in ('p50', 'p99', 'max'))
            assert 0.0 < p50 <= p99 <= worst, row


def test_the_floor_beside_the_planner_gets_the_robots_latest_state() -> None:
    """Mirror: the robot's latest measured state, once; nothing before the robot measured."""
    from types import SimpleNamespace

    from bipedplan_ros.tools.bench import node_loop

    robot = SimpleNamespace(record=[])
    mirror = node_loop.Mirror(robot)
    assert mirror(5) is None
    robot.record.append((0, np.ones(2), np.zeros(2)))
    now, position, velocity = mirror(7)
    assert now == 7 and position.tolist() == [1.0, 1.0] and mirror(8) is None
    robot.record.append((2, np.zeros(2), np.ones(2)))
    assert mirror(9)[2].tolist() == [1.0, 1.0]
