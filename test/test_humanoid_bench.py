# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The humanoid section of ``bipedplan bench``: ``--humanoid --quick`` runs it alone, fast."""

from __future__ import annotations

import json
import math

import pytest

pytest.importorskip('mujoco')
pytest.importorskip('mink')

from bipedplan_ros.tools.bench import cli  # noqa: E402


def test_bench_humanoid_quick_reports_the_pushed_walk(tmp_path, capsys) -> None:
    """bipedplan bench --humanoid --quick: the pushed walk's figures, the frontier skipped.

    The walk arrives without falling, its CoP within 2 cm RMS of the planned ZMP, and the
    JSON has no NaN; only that section ran.
    """
    out = tmp_path / 'bench.json'
    assert cli.main(['--humanoid', '--quick', '--json', str(out)]) == 0
    text = out.read_text()
    assert 'NaN' not in text
    data = json.loads(text)
    assert 'timing' not in data and 'robustness' not in data
    hum = data['humanoid']
    walk = hum['walk']
    assert walk['fell'] is False and walk['final_error_m'] < 0.05, walk
    assert 0.0 < walk['zmp_tracking_rms_walking_m'] < 0.02, walk
    assert walk['real_time_factor'] > 0.0 and walk['simulated_s'] == pytest.approx(6.0)
    # (On its CPU time the loop is never slower than on the wall clock.)
    assert walk['cpu_real_time_factor'] >= 0.9 * walk['real_time_factor'], walk
    assert hum['frontier'] == {'error': 'skipped in --quick'}
    assert hum['ankle_bound_m_s'] == pytest.approx(math.sqrt(9.81 / 0.8) * 0.1)
    printed = capsys.readouterr().out
    assert 'Humanoid (MuJoCo biped' in printed and 'real-time factor' in printed


def test_late_backward_push_is_recovered_with_the_swing_bound() -> None:
    """A 0.7 m/s backward push 50 ms before a touchdown, stepping in place: recovered.

    The frontier cell that was 0.525 m/s (0.37 of the LIP robot's 1.406) while the planner
    could move the next foothold 12 cm in the swing's last 50 ms: with the humanoid's
    ``swing_foot_acceleration`` (``HUMANOID_PARAMS``) the foothold stays where the foot can
    go, and 0.70 m/s (half the LIP robot's) is recovered, the robot at rest.
    """
    from bipedplan_ros.humanoid import bench
    from bipedplan_ros.humanoid.sim import HUMANOID_PARAMS

    assert HUMANOID_PARAMS.swing_foot_acceleration > 0.0
    assert bench.humanoid_trial('backward', 0.9)(0.70)
