# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The humanoid's parts on their own: swing references, wrench sharing, sampled paths."""

from __future__ import annotations

import math

from lip_robot import run_closed_loop
import numpy as np
import pytest

pytest.importorskip('mujoco')
pytest.importorskip('mink')

from bipedplan_ros.core.basis import quintic_coefficients  # noqa: E402
from bipedplan_ros.humanoid.feet import quintic_from_state, SoleReferences  # noqa: E402
from bipedplan_ros.humanoid.path_references import (  # noqa: E402
    PathReferences, SampledPath)
from bipedplan_ros.humanoid.wrench import foot_shares  # noqa: E402


def test_quintic_from_rest_is_the_swing_quintic() -> None:
    """From rest, the retargeting quintic is the rest-to-rest swing of eq. (24)."""
    coeffs = quintic_from_state(np.zeros((3, 1)), np.array([1.0]), 0.4)
    assert coeffs[:, 0] == pytest.approx(quintic_coefficients(0.4))


def test_quintic_from_state_meets_both_ends() -> None:
    """A retarget starts at the present position, velocity, acceleration, ends at rest."""
    rng = np.random.default_rng(3)
    start = rng.normal(size=(3, 2))
    end = rng.normal(size=2)
    d = 0.3
    c = quintic_from_state(start, end, d)
    poly = [np.polynomial.Polynomial(c[:, k]) for k in range(2)]
    for k in range(2):
        assert [poly[k](0.0), poly[k].deriv()(0.0), poly[k].deriv(2)(0.0)] == pytest.approx(
            start[:, k])
        assert [poly[k](d), poly[k].deriv()(d), poly[k].deriv(2)(d)] == pytest.approx(
            [end[k], 0.0, 0.0], abs=1e-9)


def test_sole_references_follow_a_walk() -> None:
    """Over a LIP walk, swings peak at swing_height and land on the planned footholds.

    A supporting sole stays on the floor, at rest.
    """
    run = run_closed_loop(goal=(1.0, 0.0, 0.0), duration=4.0, period=0.01, keep_plans=True)
    soles = SoleReferences(0.05)
    heights = {'left': [], 'right': []}
    for plan in run.plans:
        soles.update(plan, plan.t0)
        for side, ref in soles.at(plan.t0).items():
            heights[side].append(ref.position[2])
            if ref.support:
                assert ref.position[2] == 0.0
                assert np.all(ref.velocity == 0.0)
    for values in heights.values():
        assert max(values) == pytest.approx(0.05, abs=2e-3)
    final = soles.at(run.times[-1])
    feet = run.planner.feet
    for side, ref in final.items():
        assert ref.support
        assert ref.position[:2] == pytest.approx(feet[side].position, abs=1e-3)


def test_foot_shares_put_the_zmp_where_asked() -> None:
    """Shared between two soles, the force-weighted CoPs sum to a ZMP inside the support."""
    soles = {'left': (np.array([0.0, 0.1]), 0.0), 'right': (np.array([0.2, -0.1]), 0.3)}
    for zmp in (np.array([0.1, 0.0]), np.array([0.05, 0.04]), np.array([0.18, -0.09])):
        shares = foot_shares(zmp, soles, margin=0.0)
        assert sum(share for share, _ in shares.values()) == pytest.approx(1.0)
        assert sum(share * cop for share, cop in shares.values()) == pytest.approx(zmp)


def test_foot_shares_keep_the_cop_on_the_sole() -> None:
    """A ZMP off a single support sole is moved onto it (minus the margin)."""
    shares = foot_shares(np.array([0.5, 0.3]), {'left': (np.zeros(2), 0.0)}, margin=0.01)
    share, cop = shares['left']
    assert share == 1.0
    assert cop == pytest.approx([0.09, 0.04])


def test_sampled_path_is_c1_and_exact_at_samples() -> None:
    """The Hermite path passes through its samples; its rate is the slope of its values."""
    times = np.linspace(0.0, 1.0, 11)
    values = np.column_stack([np.sin(3 * times), times**2])
    path = SampledPath(times, values)
    for t, v in zip(times, values):
        assert path.at(t)[0] == pytest.approx(v)
    for t in (0.13, 0.5, 0.77):
        h = 1e-6
        slope = (path.at(t + h)[0] - path.at(t - h)[0]) / (2 * h)
        assert path.at(t)[1] == pytest.approx(slope, rel=1e-4, abs=1e-6)
    left, right = path.at(0.3 - 1e-9)[1], path.at(0.3 + 1e-9)[1]
    assert left == pytest.approx(right, rel=1e-5)


def test_path_references_support_from_the_floor() -> None:
    """A sole on z = 0 is in support; one above the floor between samples is swinging."""
    soles = {'left': (np.array([0, 0.1, 0.0]), 0.0), 'right': (np.array([0, -0.1, 0.0]), 0.0)}
    refs = PathReferences(3.5, np.zeros(2), soles)
    times = np.array([0.0, 0.04, 0.08, 0.12])
    positions = np.array([[0, 0.1, 0], [0, 0.1, 0], [0.05, 0.1, 0.03], [0.1, 0.1, 0.0]])
    refs.set_sole('left', times, positions, np.zeros(4))
    assert refs.at(0.02).soles['left'].support
    assert not refs.at(0.05).soles['left'].support
    assert refs.at(0.2).soles['left'].support
    assert refs.at(0.2).soles['left'].position == pytest.approx([0.1, 0.1, 0.0])
    assert refs.at(0.05).soles['right'].support
    assert math.isclose(refs.at(0.05).soles['left'].yaw, 0.0)


def test_gif_is_written_from_frames(tmp_path) -> None:
    """Frames become an animated GIF with one image per frame."""
    from PIL import Image

    from bipedplan_ros.humanoid.video import write_video

    frames = [np.full((24, 32, 3), 40 * k, dtype=np.uint8) for k in range(4)]
    path = write_video(frames, tmp_path / 'clip.gif', fps=10)
    with Image.open(path) as gif:
        assert gif.n_frames == 4 and gif.size == (32, 24)
    with pytest.raises(ValueError, match='.gif or .mp4'):
        write_video(frames, tmp_path / 'clip.avi')


def test_video_of_a_short_stand(tmp_path) -> None:
    """Filmed offscreen (EGL) in its own process, 0.4 s of standing is a GIF of 10 frames' time.

    Skipped where this machine has no offscreen OpenGL.
    """
    import os
    import subprocess
    import sys

    from PIL import Image

    code = ('import sys\n'
            'from bipedplan_ros.humanoid.sim import HumanoidSimulation\n'
            'from bipedplan_ros.humanoid.video import VideoRecorder, rendering_problem\n'
            'sim = HumanoidSimulation()\n'
            'problem = rendering_problem(sim.model)\n'
            'if problem:\n'
            '    print(problem); sys.exit(3)\n'
            'sim.recorder = VideoRecorder(sim.biped, width=96, height=72)\n'
            'sim.run(0.4)\n'
            'sim.recorder.save(sys.argv[1])\n')
    env = dict(os.environ, MUJOCO_GL='egl')
    done = subprocess.run([sys.executable, '-c', code, str(tmp_path / 'stand.gif')], env=env,
                          capture_output=True, text=True, timeout=120)
    if done.returncode == 3:
        pytest.skip(done.stdout.strip())
    assert done.returncode == 0, done.stderr
    with Image.open(tmp_path / 'stand.gif') as gif:
        assert gif.size == (96, 72)
        durations = []             # (Pillow merges a frame equal to the one before it)
        for k in range(gif.n_frames):
            gif.seek(k)
            durations.append(gif.info['duration'])
    assert sum(durations) == 10 * 40


def test_foot_shares_in_the_air_are_empty() -> None:
    """Without a sole on the ground there is no ground reaction to share."""
    assert foot_shares(np.zeros(2), {}) == {}
