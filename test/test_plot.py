# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""``bipedplan plot``: figures from a recorded bag and from a plan JSON, and their helpers."""

import argparse
import json
import math
import os

import matplotlib.image
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.serialization import serialize_message
from recording_helpers import record_session

from bipedplan_ros.ros.recorder import BagWriter
from bipedplan_ros.tools import bag_data, plotting


def colours_in(png) -> tuple[np.ndarray, set]:
    """Return the image array of ``png`` and its distinct colours (quantised to 1/16)."""
    image = matplotlib.image.imread(png)
    rgb = np.round(image[..., :3] * 15).astype(int).reshape(-1, 3)
    return image, {tuple(c) for c in np.unique(rgb, axis=0)}


def has_colour(image, hex_colour, min_pixels=50) -> bool:
    """Return whether at least ``min_pixels`` pixels are within 0.08 of ``hex_colour``."""
    target = np.array([int(hex_colour[i:i + 2], 16) / 255 for i in (1, 3, 5)])
    distance = np.abs(image[..., :3] - target).max(axis=-1)
    return int((distance < 0.08).sum()) >= min_pixels


def assert_nontrivial(png) -> np.ndarray:
    """Check a PNG is a real figure: large, many colours, the plot's line colours present."""
    assert os.path.getsize(png) > 20_000
    image, colours = colours_in(png)
    assert image.shape[0] >= 500 and image.shape[1] >= 800
    assert len(colours) >= 20
    for colour in (plotting.ZMP_COLOR, plotting.COM_COLOR):
        assert has_colour(image, colour), colour
    return image


@pytest.fixture(scope='module')
def recorded_bag(tmp_path_factory) -> str:
    """A bag recorded by ``recorder`` from the planner-like publisher process."""
    session = record_session(str(tmp_path_factory.mktemp('plotbag')), stop='SIGINT',
                             rounds=30, rate=15.0)
    assert session['returncode'] == 0, session['stderr']
    return session['bag']


def test_plot_of_a_recorded_bag_is_a_nontrivial_png(recorded_bag, tmp_path) -> None:
    """``bipedplan plot BAG --out FILE`` writes a large, colourful PNG with feet and pushes."""
    out = str(tmp_path / 'bag.png')
    assert plotting.main(argparse.Namespace(input=recorded_bag, out=out)) == 0
    image = assert_nontrivial(out)
    for colour in (plotting.DCM_COLOR, plotting.LEFT_COLOR, plotting.RIGHT_COLOR,
                   plotting.PUSH_COLOR):
        assert has_colour(image, colour, min_pixels=20), colour


def test_read_bag_stitches_one_plan_per_interval(recorded_bag) -> None:
    """The stitched ZMP takes each plan's samples from its stamp to the next plan's stamp."""
    data = bag_data.read_bag(recorded_bag)
    plans = sorted(data['plans']['zmp'], key=lambda p: p[0])
    assert len(plans) >= 20
    times, xy = bag_data.stitch_plans(plans)
    assert np.all(np.diff(times) >= 0)
    middle = plans[len(plans) // 2]
    following = plans[len(plans) // 2 + 1]
    inside = (times >= middle[0]) & (times < following[0])
    expected = (middle[1] >= middle[0]) & (middle[1] < following[0])
    assert np.array_equal(xy[inside], middle[2][expected])
    assert len(data['pushes']) >= 2
    assert bag_data.not_capturable_spans(data['diagnostics'])


def test_plot_of_a_plan_json_is_a_nontrivial_png(tmp_path, monkeypatch) -> None:
    """A ``bipedplan plan``-style JSON (sagittal arrays) plots what it holds.

    The ZMP, CoM and CoM velocity lines carry the file's samples, the capture point is
    x_c + v_c / omega, the step times are marked, and the PNG is large and colourful.
    """
    omega = math.sqrt(9.81 / 0.8)
    step_times = [0.0, 0.6, 1.2, 1.8]
    alpha = [0.0, 0.2, 0.4]
    t = np.linspace(0.0, 1.8, 181)
    zmp = np.array([alpha[min(int(s / 0.6), 2)] for s in t])
    com = 0.2 * t + 0.02 * np.sin(2 * np.pi * t / 0.6)
    com_velocity = np.gradient(com, t)
    path = tmp_path / 'plan.json'
    path.write_text(json.dumps({
        'omega': omega, 'alpha': alpha, 'step_times': step_times, 't': t.tolist(),
        'zmp': zmp.tolist(), 'com': com.tolist(), 'com_velocity': com_velocity.tolist()}))
    out = str(tmp_path / 'plan.png')
    figures = drawn_figures(monkeypatch)
    assert plotting.main(argparse.Namespace(input=str(path), out=out)) == 0
    image = assert_nontrivial(out)
    assert has_colour(image, plotting.DCM_COLOR), 'the capture point is computed and drawn'
    (figure,) = figures
    position, speed = figure.axes[:2]
    lines = {ln.get_label(): ln for ln in position.get_lines() + speed.get_lines()}
    for label, want in (('ZMP', zmp), ('CoM', com), (r'CoM velocity $\dot{x}_c$', com_velocity),
                        (r'capture point $x_u = x_c + \dot{x}_c/\omega$',
                         com + com_velocity / omega)):
        np.testing.assert_allclose(lines[label].get_xdata(), t, atol=1e-12)
        np.testing.assert_allclose(lines[label].get_ydata(), want, atol=1e-12)
    marks = sorted(ln.get_xdata()[0] for ln in position.get_lines()
                   if ln.get_linestyle() == ':' and ln.get_color() == 'grey')
    assert marks == pytest.approx(step_times)


def test_stitch_plans_takes_the_latest_plan_not_after_each_time() -> None:
    """Each instant's value comes from the latest plan stamped at or before it."""
    times = np.arange(0.0, 3.0, 0.1)
    plans = [(stamp, times, np.column_stack((np.full_like(times, stamp), times)))
             for stamp in (1.0, 0.0, 2.0)]
    stitched_t, stitched = bag_data.stitch_plans(plans)
    assert np.allclose(stitched_t, times)
    assert np.allclose(stitched[:, 0], np.floor(times + 1e-9))


def test_not_capturable_spans_close_at_the_next_good_report() -> None:
    """A span opens at the first "not capturable" report and closes at the next good one."""
    reports = [(0.0, False), (1.0, True), (1.5, True), (2.0, False), (3.0, True), (3.5, True)]
    assert bag_data.not_capturable_spans(reports) == [(1.0, 2.0), (3.0, 3.5)]


def test_foot_sides_from_the_com_and_from_markers() -> None:
    """Feet left of the CoM along their yaw are left; a footprint marker overrides."""
    com_t = np.array([0.0, 10.0])
    com_xy = np.array([[0.0, 0.0], [1.0, 0.0]])
    feet = [(1.0, 0.1, 0.1, 0.0), (2.0, 0.2, -0.1, 0.0), (3.0, 0.3, 0.1, math.pi)]
    assert bag_data.foot_sides(feet, com_t, com_xy) == [1, -1, -1]
    assert bag_data.foot_sides(feet, com_t, com_xy, [(0.3, 0.1, 1)]) == [1, -1, 1]


def drawn_figures(monkeypatch) -> list:
    """The matplotlib figures saved from now on (Figure.savefig still writes the file)."""
    from matplotlib.figure import Figure

    saved, savefig = [], Figure.savefig

    def keep(figure, *args, **kwargs) -> None:
        saved.append(figure)
        savefig(figure, *args, **kwargs)

    monkeypatch.setattr(Figure, 'savefig', keep)
    return saved


def test_a_bag_with_only_the_measured_state_still_plots(tmp_path, monkeypatch) -> None:
    """Without plans, footsteps or markers the measured CoM alone is drawn, as recorded.

    The figure's x(t) and y(t) panels hold the line 'CoM, measured' with the bag's times
    (from the first stamp) and coordinates, the plane panel its path, the title says no
    plan and no push, and the PNG is written in black on white.
    """
    bag = BagWriter(str(tmp_path / 'bag'), fsync=False)
    bag.add_topic('/com_state', 'nav_msgs/msg/Odometry')
    times = 0.01 * np.arange(200)
    xy = np.column_stack([0.01 * np.arange(200), 0.05 * np.sin(np.arange(200) / 10)])
    for i in range(200):
        msg = Odometry()
        msg.header.frame_id = 'world'
        msg.header.stamp.sec, msg.header.stamp.nanosec = 100 + i // 100, (i % 100) * 10_000_000
        msg.pose.pose.position.x, msg.pose.pose.position.y = xy[i]
        bag.write('/com_state', 100_000_000_000 + i * 10_000_000, serialize_message(msg))
    bag.close()
    out = str(tmp_path / 'measured.png')
    figures = drawn_figures(monkeypatch)
    plotting.plot_bag(bag.bag_dir, out)
    (figure,) = figures
    x_axis, y_axis, plane = figure.axes[:3]
    for axis, dim in ((x_axis, 0), (y_axis, 1)):
        (line,) = [ln for ln in axis.get_lines() if ln.get_label() == 'CoM, measured']
        np.testing.assert_allclose(line.get_xdata(), times, atol=1e-9)
        np.testing.assert_allclose(line.get_ydata(), xy[:, dim], atol=1e-12)
    paths = [ln for ln in plane.get_lines() if len(ln.get_xdata()) == 200]
    assert len(paths) == 1
    np.testing.assert_allclose(np.column_stack([paths[0].get_xdata(), paths[0].get_ydata()]),
                               xy, atol=1e-12)
    assert '0 plans over 2.0 s, 0 push(es)' in figure.get_suptitle()
    image, _ = colours_in(out)
    assert image.shape[1] >= 800 and has_colour(image, '#000000', min_pixels=200)


def test_an_empty_bag_is_refused_with_a_reason(tmp_path) -> None:
    """A bag without anything to plot raises ValueError naming the bag."""
    bag = BagWriter(str(tmp_path / 'empty'), fsync=False)
    bag.close()
    with pytest.raises(ValueError, match='no reference, footstep or com_state'):
        plotting.plot_bag(bag.bag_dir, str(tmp_path / 'empty.png'))


def test_break_gaps_cuts_lines_only_where_no_plan_had_samples() -> None:
    """NaN rows go where samples are more than three sample periods apart, nowhere else."""
    times = np.array([0.0, 0.01, 0.02, 0.5, 0.51])
    values = np.arange(10.0).reshape(5, 2)
    cut_t, cut_v = bag_data.break_gaps(times, values, spacing=0.01)
    assert np.array_equal(np.isnan(cut_t), [False, False, False, True, False, False])
    assert np.isnan(cut_v[3]).all() and np.array_equal(cut_v[4], values[3])
    same_t, _ = bag_data.break_gaps(times[:3], values[:3], spacing=0.01)
    assert np.array_equal(same_t, times[:3])
