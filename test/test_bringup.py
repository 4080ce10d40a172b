# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""bringup, the entry script: the scenario end to end, a crash report, Ctrl-C.

Kept apart from test_closed_loop.py so that no other planner runs (and publishes on
/diagnostics) while bringup's own processes do.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys

from node_helpers import CONFIG, kill_tree, read_lines_until, run_or_kill

#: The robot must end this close to the goal [m].
GOAL_TOLERANCE = 0.1
#: Scenario length [s] (the default scenario needs about 10 s).
DURATION = 15.0


def test_bringup_runs_the_scenario_and_reports_a_summary(tmp_path) -> None:
    """`bringup` starts planner and robot as processes, walks to the goal through the push.

    Stops them cleanly and writes a summary with steps, pushes, error and latencies.
    """
    summary_path = tmp_path / 'summary.json'
    run = run_or_kill(
        [sys.executable, '-m', 'bipedplan_ros.tools.bringup', '--duration', str(DURATION),
         '--quiet', '--summary-json', str(summary_path), '--log-dir', str(tmp_path / 'logs')],
        timeout=90)
    assert run.returncode == 0, run.stdout + run.stderr
    summary = json.loads(summary_path.read_text())
    assert summary['crashed'] == [] and not summary['interrupted']
    assert all('exit 0' in how for how in summary['stopped'].values()), summary['stopped']
    assert summary['steps_taken'] >= 5
    warnings = (tmp_path / 'logs' / 'planner_node.log').read_text()
    assert summary['pushes_recovered'] == len(summary['pushes']) == 1, warnings
    assert summary['final_com_error_m'] < GOAL_TOLERANCE
    assert summary['latency_ms']['n'] > 100 and summary['latency_ms']['p50'] > 0
    assert summary['markers_received'] > 0
    assert 'summary' in run.stdout and 'pushes recovered 1/1' in run.stdout


def test_bringup_reports_a_process_that_dies_and_stops_the_rest(tmp_path) -> None:
    """With parameters the planner refuses, bringup names the dead process, shows its output.

    Stops the robot and exits with status 1.
    """
    bad = tmp_path / 'bad.yaml'
    bad.write_text(CONFIG.read_text().replace('min_step_width: 0.1', 'min_step_width: 0.9'))
    run = run_or_kill(
        [sys.executable, '-m', 'bipedplan_ros.tools.bringup', '--duration', '5', '--quiet',
         '--params-file', str(bad), '--log-dir', str(tmp_path / 'logs')], timeout=60)
    assert run.returncode == 1
    assert 'planner_node exited with status 1' in run.stdout
    assert 'min_step_width' in run.stdout
    assert 'sim_node SIGINT' in run.stdout


def test_bringup_stops_everything_cleanly_on_ctrl_c(tmp_path) -> None:
    """SIGINT to bringup (Ctrl-C) stops planner and robot with SIGINT.

    Prints the summary of the run so far and exits with status 130.
    """
    process = subprocess.Popen(
        [sys.executable, '-m', 'bipedplan_ros.tools.bringup', '--duration', '60',
         '--log-dir', str(tmp_path / 'logs')],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        lines = read_lines_until(process, lambda line: ' goal (' in line, 60.0)
        process.send_signal(signal.SIGINT)
        out, _ = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            kill_tree(process)
            process.communicate()
    text = ''.join(lines) + out
    assert process.returncode == 130, text
    assert 'planner_node SIGINT -> exit 0' in text and 'sim_node SIGINT -> exit 0' in text
    assert 'summary' in text
