# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""bringup's parts that need no ROS: options, observations, push judgement, summary, stop."""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from bipedplan_ros.tools.bringup import (Child, format_summary, judge_push, make_summary,
                                         Observations, parse_args, parse_push, PLANNER_STATUS,
                                         prepare_bag_dir, RunOutcome, stop_children)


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
    assert judged == {'push': [0.2, 0.1], 'time': 3.0, 'recovered': True, 'capturable': True,
                      'speed': pytest.approx(0.5), 'judged_early': True}
    seen.see_state(1, np.zeros(2), np.array([1.2, 0.0]))
    assert not judge_push(seen, 0.2, 0.1, 3.0)['recovered']


def test_summary_counts_states_by_their_stamps_and_prints_the_pushes() -> None:
    """States are counted from their stamps at the robot's rate; unsent pushes are named."""
    seen = Observations()
    seen.see_state(1_000_000_000, np.array([1.95, 0.01]), np.zeros(2))
    seen.see_state(3_000_000_000, np.array([1.95, 0.0]), np.zeros(2))
    for stamp in range(10):
        seen.see_plan(stamp, 2_000_000, [])
    seen.see_diagnostics([_status(PLANNER_STATUS, 1, 'slow', solve_time_p50_ms='0.05',
                                  solve_time_p99_ms='0.2', solve_time_max_ms='1.5')])
    pushes = [judge_push(seen, 0.2, 0.1, 3.0)]
    summary = make_summary(seen, RunOutcome(
        goal=(2.0, 0.0), sim_rate=500.0, pushes=pushes, pushes_planned=2, crashed=[],
        stopped={'sim_node': 'SIGINT -> exit 0'}, interrupted=False, log_dir='/tmp/x'))
    assert summary['states_published'] == 1001
    assert summary['states_answered'] == pytest.approx(10 / 1001)
    assert summary['final_com_error_m'] == pytest.approx(0.05)
    assert summary['latency_ms']['p50'] == pytest.approx(2.0) and summary['latency_ms']['n'] == 10
    assert summary['solve_time_ms'] == {'p50': 0.05, 'p99': 0.2, 'max': 1.5}
    assert summary['last_status'] == {'level': 'WARN', 'message': 'slow'}
    text = format_summary(summary, 500.0)
    assert text.startswith('summary\n  final CoM (1.950, 0.000) m, goal (2.00, 0.00) m')
    assert 'pushes recovered 0/1 (1 not sent: the run ended first)' in text
    assert '(+0.20, +0.10) m/s at 3.0 s: NOT recovered' in text
    assert 'states answered 1.0% (10 plans for ~1001 states at 500 Hz' in text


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
    """A child that stops on SIGINT is stopped by it; one that has ended is only reported."""
    log = tmp_path / 'sleep.log'
    sleeping = Child('sleeper', subprocess.Popen(['sleep', '30']), log)
    done = Child('done', subprocess.Popen([sys.executable, '-c', 'pass']), log)
    done.process.wait()
    assert stop_children([sleeping, done]) == {'sleeper': 'SIGINT -> exit -2', 'done': 'exit 0'}
