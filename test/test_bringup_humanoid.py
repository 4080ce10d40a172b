# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""``bringup --robot humanoid --lockstep``: the MuJoCo biped walks to a goal through a push.

One run (a module fixture, ~40 s here) with the bag, the plot, the summary JSON and a GIF,
which the tests read; then ``--robot lip --lockstep`` for the keys that hold by
construction on the LIP. Lockstep makes both runs the same on a loaded machine.
"""

from __future__ import annotations

import json
from pathlib import Path
import sys

import matplotlib.image
from node_helpers import run_or_kill
import numpy as np
import pytest

from bipedplan_ros.ros.bag import read_metadata
from bipedplan_ros.tools import plotting
from bipedplan_ros.tools.bag_data import iter_bag_messages

pytest.importorskip('mujoco')
pytest.importorskip('mink')

GOAL = (0.8, 0.0)
PUSH = (0.2, 0.1, 1.5)      # [m/s, m/s, s]
DURATION = 6.0              # [s] simulated
ARRIVAL = 0.05              # [m] final CoM from the goal
ZMP_RMS = 0.02              # [m] measured CoP against the planned ZMP


def _bringup(tmp_path: Path, *args: str, timeout: float = 240.0) -> tuple[dict, str]:
    """Run ``bringup --lockstep`` with ``args`` and a summary JSON; its summary and output."""
    summary = tmp_path / 'summary.json'
    run = run_or_kill([sys.executable, '-m', 'bipedplan_ros.tools.bringup', '--lockstep',
                       '--quiet', '--summary-json', str(summary), '--log-dir',
                       str(tmp_path / 'logs'), '--goal', f'{GOAL[0]},{GOAL[1]}',
                       '--push', '{},{}@{}'.format(*PUSH), '--duration', str(DURATION),
                       *args], timeout=timeout)
    assert run.returncode == 0, run.stdout + run.stderr
    return json.loads(summary.read_text()), run.stdout


@pytest.fixture(scope='module')
def humanoid_run(tmp_path_factory) -> dict:
    """The humanoid's lockstep run with bag, plot and video; what it left."""
    tmp_path = tmp_path_factory.mktemp('humanoid_bringup')
    files = {'bag': tmp_path / 'bag', 'plot': tmp_path / 'run.png', 'video': tmp_path / 'run.gif'}
    summary, out = _bringup(tmp_path, '--robot', 'humanoid', '--bag', str(files['bag']),
                            '--plot', str(files['plot']), '--video', str(files['video']))
    return {'summary': summary, 'out': out, **files}


def test_humanoid_walks_to_the_goal_through_the_push(humanoid_run) -> None:
    """It does not fall, recovers the push, ends within 5 cm of the goal at rest.

    Its measured CoP follows the planned ZMP within 2 cm RMS, and the summary has every
    key of the contract with its value.
    """
    summary = humanoid_run['summary']
    assert summary['robot'] == 'humanoid' and summary['lockstep'] is True
    assert summary['fell'] is False
    assert summary['goal'] == list(GOAL)
    assert np.linalg.norm(np.subtract(summary['final_com'], GOAL)) < ARRIVAL, summary
    assert np.linalg.norm(summary['final_com_velocity']) < 0.05, summary
    (push,) = summary['pushes']
    assert push['velocity'] == list(PUSH[:2]) and push['time'] == PUSH[2]
    assert push['recovered'] is True and push['judged_early'] is False, push
    assert 0.0 < summary['zmp_tracking_rms'] <= ZMP_RMS, summary
    assert summary['zmp_tracking_rms_walking'] <= ZMP_RMS, summary
    assert summary['zmp_tracking_samples'] > 0.8 * DURATION * 500
    assert 0.0 < summary['real_time_factor'] < 20.0
    assert summary['steps_taken'] >= 4
    assert summary['crashed'] == [] and not summary['interrupted']


def test_humanoid_bag_holds_the_measured_cop_and_the_plot_draws_it(humanoid_run) -> None:
    """The bag has measured_zmp, the sole references and the push; the plot shows the CoP."""
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in read_metadata(str(humanoid_run['bag']))['topics_with_message_count']}
    for topic in ('/measured_zmp', '/com_state', '/zmp_reference', '/left_foot_reference',
                  '/right_foot_reference'):
        assert counts.get(topic, 0) > 0.8 * DURATION * 500, (topic, counts)
    assert counts.get('/push') == 1 and counts.get('/joint_states', 0) > 100, counts
    cops = np.array([(msg.point.x, msg.point.y) for _, _, msg in iter_bag_messages(
        str(humanoid_run['bag']), skip=lambda topic, _: topic != '/measured_zmp')])
    assert len(cops) == counts['/measured_zmp'] and np.isfinite(cops).all()
    assert cops[:, 0].max() > GOAL[0] - 0.2           # the CoP went along with the walk
    image = matplotlib.image.imread(humanoid_run['plot'])
    target = np.array([int(plotting.COP_COLOR[i:i + 2], 16) / 255 for i in (1, 3, 5)])
    assert (np.abs(image[..., :3] - target).max(axis=-1) < 0.08).sum() > 200
    assert f'plot {humanoid_run["plot"]}' in humanoid_run['out']


def test_humanoid_run_is_filmed_where_offscreen_gl_works(humanoid_run) -> None:
    """With --video FILE.gif the run is a GIF as long as the run (25 frames a second).

    Skipped where this machine has no offscreen OpenGL (bringup says so and goes on).
    """
    from PIL import Image

    out = humanoid_run['out']
    if 'no video:' in out:
        pytest.skip('no offscreen OpenGL here: ' + out.split('no video:', 1)[1].splitlines()[0])
    assert f'video {humanoid_run["video"]}' in out
    with Image.open(humanoid_run['video']) as gif:
        assert gif.size == (480, 360) and gif.n_frames > 2 * DURATION
        seconds = 0.0              # (Pillow merges a frame equal to the one before it)
        for k in range(gif.n_frames):
            gif.seek(k)
            seconds += gif.info['duration'] / 1000
    assert DURATION <= seconds <= DURATION + 3.0


def test_lip_lockstep_run_has_the_same_summary_keys(tmp_path) -> None:
    """--robot lip --lockstep walks the same scenario; no video (said), a tracking RMS of 0.

    The LIP integrates its CoM under the planned ZMP itself and cannot fall.
    """
    summary, out = _bringup(tmp_path, '--robot', 'lip', '--video', str(tmp_path / 'x.gif'),
                            timeout=120.0)
    assert 'no video: the LIP robot has no body to film' in out
    assert summary['robot'] == 'lip' and summary['fell'] is False
    assert summary['zmp_tracking_rms'] == 0.0 and summary['zmp_tracking_samples'] == 0
    assert np.linalg.norm(np.subtract(summary['final_com'], GOAL)) < ARRIVAL, summary
    (push,) = summary['pushes']
    assert push['recovered'] is True and push['velocity'] == list(PUSH[:2])
    assert summary['real_time_factor'] > 0.0 and summary['video'] is None
    assert not (tmp_path / 'x.gif').exists()
