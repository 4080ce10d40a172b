# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""bringup's parts that need no ROS: options, observations, push judgement, summary, stop."""

from __future__ import annotations

import argparse
import math
import signal
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from bipedplan_ros.tools.bringup import (Child, format_summary, judge_push, make_summary,
                                         Observations, parse_args, parse_push, PLANNER_STATUS,
                                         prepare_bag_dir, RunOutcome, stop_children)
from bipedplan_ros.tools.bringup.options import parse_goal
from bipedplan_ros.tools.bringup.tracking import ZmpTracking


def _status(name: str, level: int, message: str, **values: str) -> SimpleNamespace:
    """A stand-in for a diagnostic_msgs/DiagnosticStatus."""
    pairs = [SimpleNamespace(key=k, value=v) for k, v in values.items()]
    return SimpleNamespace(name=name, level=bytes([level]), message=message, values=pairs)


def test_parse_push_reads_velocity_and_time_and_refuses_bad_text() -> None:
    """``VX,VY@T`` gives (vx, vy, t); a missing time, a negative time or NaN are refused."""
    assert parse_push('-0.2,0.1@5') == (-0.2, 0.1, 5.0)
    for text, reason in (('0.2,0.1', 'VX,VY@T'), ('0.2,0.1@-1', '>= 0'),
                         ('nan,0@1', 'non-finite'), ('0.2@1', 'X,Y')):
        with pytest.raises(argparse.ArgumentTypeError, match=reason):
            parse_push(text)


def test_default_and_no_push() -> None:
    """Without --push the default push is sent; --no-push sends none."""
    assert parse_args([]).push == [(0.2, 0.1, 3.0)]
    assert parse_args(['--no-push']).push == []
    assert parse_args(['--push=-0.1,0@2', '--push', '0,0.3@4']).push == [(-0.1, 0.0, 2.0),
                                                                         (0.0, 0.3, 4.0)]


def test_a_step_is_counted_when_a_plan_comes_after_the_planned_touchdown() -> None:
    """A plan stamped at or after the previous plan's next touchdown counts one step."""
    seen = Observations()
    seen.see_plan(100, 1, [150, 300])
    seen.see_plan(149, 1, [150, 300])
    assert seen.steps == 0 and seen.footholds_left == 2
    seen.see_plan(150, 1, [300])
    assert seen.steps == 1 and seen.next_touchdown_ns == 300 and seen.footholds_left == 1
    seen.see_plan(400, 1, [])
    assert seen.steps == 2 and seen.next_touchdown_ns is None
    seen.see_plan(500, 1, [])
    assert seen.steps == 2 and seen.references == 5 and seen.latencies_ns == [1] * 5


def test_only_the_planners_status_is_kept() -> None:
    """Of the statuses on /diagnostics, only the planner's is kept, with its values."""
    seen = Observations()
    seen.see_diagnostics([_status('other: thing', 2, 'bad', capturable='false'),
                          _status(PLANNER_STATUS, 0, 'ok', capturable='true')])
    assert seen.status.message == 'ok' and seen.values == {'capturable': 'true'}


def test_a_push_is_recovered_when_capturable_and_slow() -> None:
    """Recovered needs a capturable plan and a CoM slower than 1 m/s; no state, no speed."""
    seen = Observations()
    assert math.isnan(judge_push(seen, 0.2, 0.1, 3.0)['speed'])
    seen.see_diagnostics([_status(PLANNER_STATUS, 0, 'ok', capturable='true')])
    seen.see_state(0, np.zeros(2), np.array([0.3, 0.4]))
    judged = judge_push(seen, 0.2, 0.1, 3.0, early=True)
    assert judged == {'push': [0.2, 0.1], 'velocity': [0.2, 0.1], 'time': 3.0,
                      'recovered': True, 'capturable': True, 'speed': pytest.approx(0.5),
                      'fell': False, 'judged_early': True}
    seen.see_state(1, np.zeros(2), np.array([1.2, 0.0]))
    assert not judge_push(seen, 0.2, 0.1, 3.0)['recovered']


def test_a_robot_that_fell_has_not_recovered() -> None:
    """An ERROR "fallen" status of the humanoid, or its CoM below 60 % of its height: a fall."""
    seen = Observations()
    seen.see_diagnostics([_status(PLANNER_STATUS, 0, 'ok', capturable='true')])
    seen.see_state(0, np.array([0.0, 0.0, 0.8]), np.zeros(2))
    seen.see_state(1, np.array([0.0, 0.0, 0.4]), np.zeros(2))
    assert seen.fell and not judge_push(seen, 0.2, 0.0, 1.0)['recovered']
    standing = Observations()
    standing.see_diagnostics([_status('/humanoid_sim: humanoid', 0, 'standing')])
    assert not standing.fell
    standing.see_diagnostics([_status('/humanoid_sim: humanoid', 2, 'fallen at t=1.000 s')])
    assert standing.fell and standing.robot_message == 'fallen at t=1.000 s'


def test_steps_are_counted_when_plans_in_between_are_missed() -> None:
    """A node that gets only every few plans counts each touchdown the last one it had passed."""
    seen = Observations()
    seen.see_plan(0, None, [100, 200, 300, 400])
    seen.see_plan(250, None, [300, 400])
    assert seen.steps == 2 and seen.latencies_ns == [] and seen.last_plan_ns == 250
    seen.see_plan(500, 1, [])
    assert seen.steps == 4 and seen.latencies_ns == [1]


def test_real_time_factor_counts_from_the_start_of_the_scenario() -> None:
    """States before start_clock do not count; after it, stamp seconds over wall seconds."""
    seen = Observations()
    seen.see_state(0, np.zeros(2), np.zeros(2), wall=0.0)
    assert seen.real_time_factor() is None
    seen.start_clock()
    seen.see_state(10_000_000_000, np.zeros(2), np.zeros(2), wall=100.0)
    seen.see_state(12_000_000_000, np.zeros(2), np.zeros(2), wall=104.0)
    assert seen.real_time_factor() == pytest.approx(0.5)


def test_real_time_factor_is_the_robots_own_when_it_reports_one() -> None:
    """A robot that slipped its clock has stamps at wall speed: its own figure counts."""
    seen = Observations()
    seen.start_clock()
    seen.see_state(0, np.zeros(2), np.zeros(2), wall=0.0)
    seen.see_state(4_000_000_000, np.zeros(2), np.zeros(2), wall=4.0)
    assert seen.real_time_factor() == pytest.approx(1.0) and seen.robot_slips() is None
    seen.see_diagnostics([_status('/humanoid_sim: humanoid', 0, 'standing',
                                  real_time_factor='0.412', slips='7')])
    assert seen.real_time_factor() == pytest.approx(0.412) and seen.robot_slips() == 7


def _zmp_path(stamp_ns: int, times_ns, xs) -> bytes:
    """The CDR of a zmp_reference stamped ``stamp_ns``: poses at ``times_ns``, x = ``xs``."""
    from bipedplan_ros.ros.paths import CdrPath

    path = CdrPath('world')
    path.write(stamp_ns, np.asarray(times_ns, dtype=np.int64),
               np.column_stack((xs, np.zeros(len(xs)))))
    return bytes(path.data())


def test_cop_is_compared_with_the_plan_in_force_a_period_before_its_stamp() -> None:
    """The CoP stamped s meets the ZMP at s - period of the latest plan stamped by then.

    It waits for that plan; the RMS over all CoPs and over those of walking plans.
    """
    period = 2_000_000
    tracking = ZmpTracking(period)
    tracking.see_plan(0, _zmp_path(0, [0, 40_000_000], [0.0, 0.4]))   # x = 0.01 per ms
    tracking.see_walking(0, True)
    tracking.see_cop(period, 0.05, 0.0)            # at 0 ms: plan 0, x = 0
    tracking.see_cop(2 * period, 0.02, 0.0)        # at 2 ms: a plan of 2 ms may still come
    tracking.see_cop(3 * period, 0.0, 0.0)
    assert tracking.squares == [pytest.approx(0.0025)]
    tracking.see_plan(2 * period, _zmp_path(2 * period, [2 * period, 40_000_000],
                                            [0.1, 0.1]))
    tracking.see_walking(2 * period, False)
    # At 2 ms plan 0 was in force (x = 0.02), at 4 ms the new one (x = 0.1).
    assert tracking.squares == [pytest.approx(0.0025), pytest.approx(0.0),
                                pytest.approx(0.01)]
    assert tracking.rms() == pytest.approx(np.sqrt(0.0125 / 3))
    assert tracking.rms(walking_only=True) == pytest.approx(np.sqrt(0.0025 / 2))
    tracking.see_cop(100 * period, 0.1, 0.0)       # no later plan: compared at the end
    assert len(tracking.squares) == 3
    tracking.finish()
    assert len(tracking.squares) == 4 and tracking.squares[3] == pytest.approx(0.0)
    assert tracking.cops == 4


def test_goal_takes_an_optional_heading_in_degrees() -> None:
    """--goal X,Y faces along x; X,Y,YAW faces YAW degrees; anything else is refused."""
    args = parse_args(['--goal', '1.5,0.5,90'])
    assert args.goal == (1.5, 0.5) and args.goal_yaw == pytest.approx(math.pi / 2)
    assert parse_args(['--goal', '1,2']).goal_yaw == 0.0
    assert parse_args([]).robot == 'lip' and parse_args(['--no-sim']).robot is None
    for text in ('1', '1,2,3,4', '1,x'):
        with pytest.raises(argparse.ArgumentTypeError):
            parse_goal(text)


def test_summary_counts_states_by_their_stamps_and_prints_the_pushes() -> None:
    """States are counted from their stamps at the robot's rate; unsent pushes are named."""
    seen = Observations()
    seen.see_state(1_000_000_000, np.array([1.95, 0.01]), np.zeros(2))
    seen.see_state(3_000_000_000, np.array([1.95, 0.0]), np.zeros(2))
    for stamp in range(10):
        seen.see_plan(stamp, 2_000_000, [])
    seen.see_diagnostics([_status(PLANNER_STATUS, 1, 'slow', solve_time_p50_ms='0.05',
                                  solve_time_p99_ms='0.2', solve_time_max_ms='1.5',
                                  state_delay_p50_ms='0.25', state_delay_p99_ms='0.5',
                                  state_delay_max_ms='2.5', response_time_p50_ms='0.3',
                                  response_time_p99_ms='0.6', response_time_max_ms='0.9')])
    pushes = [judge_push(seen, 0.2, 0.1, 3.0)]
    summary = make_summary(seen, RunOutcome(
        goal=(2.0, 0.0), sim_rate=500.0, pushes=pushes, pushes_planned=2, crashed=[],
        stopped={'sim_node': 'SIGINT -> exit 0'}, interrupted=False, log_dir='/tmp/x'))
    assert summary['states_published'] == 1001
    assert summary['states_answered'] == pytest.approx(10 / 1001)
    assert summary['final_com_error_m'] == pytest.approx(0.05)
    assert summary['latency_ms']['p50'] == pytest.approx(2.0) and summary['latency_ms']['n'] == 10
    assert summary['solve_time_ms'] == {'p50': 0.05, 'p99': 0.2, 'max': 1.5}
    assert summary['response_time_ms'] == {'p50': 0.3, 'p99': 0.6, 'max': 0.9}
    assert summary['last_status'] == {'level': 'WARN', 'message': 'slow'}
    text = format_summary(summary, 500.0)
    assert text.startswith('summary\n  final CoM (1.950, 0.000) m, goal (2.00, 0.00) m')
    assert 'pushes recovered 0/1 (1 not sent: the run ended first)' in text
    assert '(+0.20, +0.10) m/s at 3.0 s: NOT recovered' in text
    assert 'states answered 1.0% (10 plans for ~1001 states at 500 Hz' in text
    assert ('in planner_node: state delay (stamp -> its callback) p50 0.25 ms, p99 0.50 ms, max '
            '2.50 ms; response (-> references out) p50 0.30 ms, p99 0.60 ms, max 0.90 ms') in text


def test_summary_of_a_run_that_saw_nothing() -> None:
    """With no state and no plan the summary has no CoM, no latency and no answer rate."""
    summary = make_summary(Observations(), RunOutcome(
        goal=(1.0, 0.0), sim_rate=500.0, pushes=[], pushes_planned=0, crashed=['planner_node'],
        stopped={}, interrupted=False, log_dir='/tmp/x'))
    assert summary['final_com'] is None and summary['final_com_error_m'] is None
    assert summary['latency_ms'] == {} and summary['states_answered'] is None
    assert format_summary(summary, 500.0).endswith('CRASHED: planner_node (output in /tmp/x)')


def test_a_bag_is_replaced_and_anything_else_is_left_alone(tmp_path) -> None:
    """An earlier bag is removed for the recorder; a folder that is not a bag is refused."""
    bag = tmp_path / 'bag'
    bag.mkdir()
    (bag / 'metadata.yaml').write_text('x')
    prepare_bag_dir(bag, print)
    assert not bag.exists()
    other = tmp_path / 'photos'
    other.mkdir()
    (other / 'cat.png').write_text('x')
    with pytest.raises(SystemExit, match='is not a bag'):
        prepare_bag_dir(other, print)
    assert (other / 'cat.png').exists()


def test_stop_children_interrupts_first(tmp_path) -> None:
    """A child that stops on SIGINT is stopped by it; one that has ended is only reported.

    (The sleeper gets SIGINT's default action: started from a shell's background job, this
    process and its children inherit SIGINT ignored, and stop_children then needs SIGTERM.)
    """
    log = tmp_path / 'sleep.log'
    sleeping = Child('sleeper', subprocess.Popen(
        ['sleep', '30'], preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL)), log)
    done = Child('done', subprocess.Popen([sys.executable, '-c', 'pass']), log)
    done.process.wait()
    assert stop_children([sleeping, done]) == {'sleeper': 'SIGINT -> exit -2', 'done': 'exit 0'}


def test_child_commands_of_the_lockstep_humanoid() -> None:
    """The lockstep humanoid starts paused and films, the planner on /clock; the CoP recorded."""
    from bipedplan_ros.tools.bringup.processes import child_commands, RobotSetup

    commands = dict(child_commands('planner.yaml', {'com_height': 0.8}, 'world', 500.0, 'bag',
                                   robot=RobotSetup('humanoid', True, '/tmp/run.gif')))
    assert set(commands) == {'planner_node', 'humanoid_sim', 'recorder'}
    assert 'use_sim_time:=true' in commands['planner_node']
    robot = commands['humanoid_sim']
    for setting in ('lockstep:=true', 'publish_clock:=true', 'paused:=true',
                    'video:=/tmp/run.gif', 'com_height:=0.8', 'world_frame:=world'):
        assert setting in robot, setting
    assert 'bipedplan_ros.ros.humanoid_sim' in robot[2]
    assert {'measured_zmp', 'left_foot_reference', 'com_state'} <= set(commands['recorder'])
    lip = dict(child_commands('planner.yaml', {}, 'world', 500.0, None, robot=RobotSetup()))
    assert set(lip) == {'planner_node', 'sim_node'}
    assert 'use_sim_time:=true' not in lip['planner_node']
    assert 'paused:=true' not in lip['sim_node']
    # The humanoid's planner follows only late foothold moves its swing foot can make,
    # unless the parameters file says otherwise; the LIP robot's is left as configured.
    assert 'swing_foot_acceleration:=30.0' in commands['planner_node']
    assert not any('swing_foot_acceleration' in arg for arg in lip['planner_node'])
    told = dict(child_commands('planner.yaml', {'swing_foot_acceleration': 5.0}, 'world',
                               500.0, None, robot=RobotSetup('humanoid')))
    assert not any('swing_foot_acceleration' in arg for arg in told['planner_node'])


def test_a_touchdown_stamped_just_after_the_plan_that_drops_it_is_a_step() -> None:
    """A touchdown 1 ns after the stamp of the plan that no longer lists it counts once."""
    seen = Observations()
    seen.see_plan(0, None, [750_000_001, 1_250_000_000])
    seen.see_plan(750_000_000, None, [1_250_000_000])
    assert seen.steps == 1
    seen.see_plan(752_000_000, None, [1_250_000_000])
    assert seen.steps == 1
    still = Observations()                  # a plan that still lists it: not yet a step
    still.see_plan(0, None, [750_000_001])
    still.see_plan(750_000_000, None, [750_000_001])
    assert still.steps == 0
    still.see_plan(752_000_000, None, [])
    assert still.steps == 1
