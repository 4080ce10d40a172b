# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Pictures of a recording or a plan: ``bipedplan plot BAG_DIR_OR_JSON --out FILE.png``.

From a bag (``plot_bag``): ZMP, CoM and capture point (DCM) against time in x and y, and
footprints with the CoM and ZMP paths in the plane. The planner publishes a new plan per
cycle, each stamped with the state it was planned from; the executed trajectory is
stitched from them (the plan in force at time t is the latest with stamp <= t) and drawn
solid, the measured ``com_state`` thin black, the last plan whole dashed. Pushes
(``push``) are marked as lines and arrows, spans where the planner reported "not
capturable" on ``/diagnostics`` are shaded.

From a ``bipedplan plan`` JSON file (``plot_plan_json``): the sagittal ZMP, CoM, DCM and
CoM velocity against time with the step boundaries.

Bags are read with ``rosbags`` (messages deserialised by its Jazzy typestore); a bag whose
recorder was killed (MCAP without footer) is read record by record instead.
"""

import json
import math
import os

import numpy as np

LEFT_COLOR = '#1f77b4'
RIGHT_COLOR = '#ff7f0e'
ZMP_COLOR = '#d62728'
COM_COLOR = '#2ca02c'
DCM_COLOR = '#9467bd'
MEASURED_COLOR = 'black'
PUSH_COLOR = '#e377c2'
NOT_CAPTURABLE_COLOR = '#d62728'
FOOT_LENGTH = 0.22  # [m] footprint drawn when the markers give no size
FOOT_WIDTH = 0.12   # [m]
MARKER_PERIOD = 0.25  # [s] between the marker arrays read for the feet's sides
PUSH_ARROW_S = 1.0  # [s] a push's arrow in the plane is this long a time of its velocity

REFERENCE_TOPICS = {'zmp': 'zmp_reference', 'com': 'com_reference', 'dcm': 'dcm_reference'}


def _stamp(stamp):
    """Return a builtin_interfaces/Time as seconds [s]."""
    return stamp.sec + stamp.nanosec * 1e-9


def _yaw(q):
    """Return the yaw [rad] of a quaternion."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def iter_bag_messages(bag_dir, skip=None):
    """Yield ``(topic, receive_time [s], message)`` of every message in a bag, time-ordered.

    Messages are deserialised with rosbags' Jazzy typestore. A bag left by a killed
    recorder (MCAP without summary and footer) is streamed up to its last complete chunk.

    :param skip: optional ``skip(topic, receive_time) -> bool``, asked before a message
        is deserialised; messages it returns True for are left out.
    """
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import get_typestore, Stores

    from ..ros.recorder import iter_mcap_records, mcap_is_complete, read_metadata

    typestore = get_typestore(Stores.ROS2_JAZZY)
    info = read_metadata(bag_dir)
    paths = [os.path.join(bag_dir, p) for p in info['relative_file_paths']]
    if all(mcap_is_complete(p) for p in paths if p.endswith('.mcap')):
        with Reader(bag_dir) as reader:
            for connection, timestamp, raw in reader.messages():
                if connection.msgtype not in typestore.fielddefs or (
                        skip and skip(connection.topic, timestamp * 1e-9)):
                    continue
                yield (connection.topic, timestamp * 1e-9,
                       typestore.deserialize_cdr(raw, connection.msgtype))
        return
    from mcap.records import Channel, Message, Schema
    records = []
    for path in paths:
        channels, schemas = {}, {}
        for record in iter_mcap_records(path):
            if isinstance(record, Schema):
                schemas[record.id] = record.name
            elif isinstance(record, Channel):
                channels[record.id] = (record.topic, schemas.get(record.schema_id, ''))
            elif isinstance(record, Message):
                topic, msgtype = channels[record.channel_id]
                if msgtype in typestore.fielddefs:
                    records.append((record.log_time, topic, msgtype, record.data))
    records.sort(key=lambda r: r[0])
    for log_time, topic, msgtype, data in records:
        if skip and skip(topic, log_time * 1e-9):
            continue
        yield topic, log_time * 1e-9, typestore.deserialize_cdr(data, msgtype)


def _path_arrays(msg):
    """Return ``(times [s], xy [m] of shape (n, 2), yaw [rad])`` of a nav_msgs/Path."""
    poses = msg.poses
    times = np.array([_stamp(p.header.stamp) for p in poses])
    xy = np.array([(p.pose.position.x, p.pose.position.y) for p in poses]).reshape(-1, 2)
    yaw = np.array([_yaw(p.pose.orientation) for p in poses])
    return times, xy, yaw


def stitch_plans(plans):
    """Stitch per-cycle plans into the executed trajectory.

    The plan in force at time t is the latest one whose stamp is <= t, so each plan
    contributes its samples from its own stamp until the next plan's stamp; the first
    plan also contributes what it has before its stamp.

    :param plans: ``(stamp [s], times [s] shape (n,), values shape (n, ...))`` tuples.
    :returns: ``(times, values)`` of the stitched trajectory, time-ordered.
    """
    plans = sorted((p for p in plans if len(p[1])), key=lambda p: p[0])
    pieces_t, pieces_v = [], []
    for i, (stamp, times, values) in enumerate(plans):
        times = np.asarray(times)
        values = np.asarray(values)
        lower = -np.inf if i == 0 else stamp
        upper = plans[i + 1][0] if i + 1 < len(plans) else np.inf
        keep = (times >= lower) & (times < upper)
        pieces_t.append(times[keep])
        pieces_v.append(values[keep])
    if not pieces_t:
        return np.zeros(0), np.zeros((0, 2))
    times = np.concatenate(pieces_t)
    values = np.concatenate(pieces_v)
    order = np.argsort(times, kind='stable')
    return times[order], values[order]


def break_gaps(times, values, spacing):
    """Insert NaN rows where consecutive samples are more than 3 ``spacing`` apart.

    So a line is not drawn across time where no plan covered the trajectory.

    :param spacing: the plans' sample period [s].
    """
    times = np.asarray(times, dtype=float)
    values = np.asarray(values, dtype=float)
    if len(times) < 2 or not spacing > 0:
        return times, values
    gaps = np.nonzero(np.diff(times) > 3.0 * spacing)[0]
    if not len(gaps):
        return times, values
    times = np.insert(times, gaps + 1, np.nan)
    values = np.insert(values, gaps + 1, np.nan, axis=0)
    return times, values


def sample_spacing(plans):
    """Return the median sample period [s] of the plans' poses (0 if none has two)."""
    steps = [np.median(np.diff(times)) for _, times, _ in plans if len(times) >= 2]
    return float(np.median(steps)) if steps else 0.0


def not_capturable_spans(diagnostics):
    """Return ``[(start, end)]`` [s] where the planner reported ERROR "not capturable".

    :param diagnostics: time-ordered ``(time [s], not_capturable: bool)``; a span ends
        at the first report that is not "not capturable" (or at the last report).
    """
    spans, start = [], None
    for t, bad in diagnostics:
        if bad and start is None:
            start = t
        elif not bad and start is not None:
            spans.append((start, t))
            start = None
    if start is not None:
        spans.append((start, diagnostics[-1][0]))
    return spans


def foot_sides(footholds, com_times, com_xy, marker_feet=()):
    """Return +1 (left) or -1 (right) per foothold.

    The side of a footprint marker (``plan_markers``, namespace ``footsteps``, blue left,
    orange right) within 2 cm decides; otherwise a foothold is left if it lies left of the
    CoM at its touchdown time, seen along the foot's yaw; without a CoM trajectory the
    sides alternate, starting from the side the second foothold's offset says.

    :param footholds: ``(touchdown [s], x [m], y [m], yaw [rad])`` tuples.
    :param marker_feet: ``(x [m], y [m], side)`` of footprint markers.
    """
    if not footholds:
        return []
    known = np.array([(x, y) for x, y, _ in marker_feet]).reshape(-1, 2)
    known_side = [side for _, _, side in marker_feet]
    if len(com_times) >= 2 or len(known):
        sides = []
        for t, x, y, yaw in footholds:
            if len(known):
                distance = np.hypot(known[:, 0] - x, known[:, 1] - y)
                nearest = int(np.argmin(distance))
                if distance[nearest] < 0.02:
                    sides.append(known_side[nearest])
                    continue
            if len(com_times) < 2:
                sides.append(-sides[-1] if sides else 1)
                continue
            cx = np.interp(t, com_times, com_xy[:, 0])
            cy = np.interp(t, com_times, com_xy[:, 1])
            lateral = -math.sin(yaw) * (x - cx) + math.cos(yaw) * (y - cy)
            sides.append(1 if lateral >= 0 else -1)
        return sides
    first = 1
    if len(footholds) >= 2:
        _, x0, y0, yaw0 = footholds[0]
        _, x1, y1, _ = footholds[1]
        first = 1 if (-math.sin(yaw0) * (x1 - x0) + math.cos(yaw0) * (y1 - y0)) < 0 else -1
    return [first * (1 if i % 2 == 0 else -1) for i in range(len(footholds))]


def read_bag(bag_dir):
    """Read what the plot needs from a bag; return a dictionary of arrays and lists.

    Keys: ``plans`` (``{'zmp'|'com'|'dcm': [(stamp, times, xy)]}``), ``footsteps``
    (``[(stamp, times, xy, yaw)]``), ``measured`` (``(times, xy)``), ``pushes``
    (``[(t, vx, vy)]``), ``diagnostics`` (``[(t, not_capturable)]``), ``foot_size``
    (length, width [m]) and ``marker_feet`` (``[(x, y, side)]`` of footprint markers).
    """
    topics = {os.path.basename(v): k for k, v in REFERENCE_TOPICS.items()}
    plans = {k: [] for k in REFERENCE_TOPICS}
    footsteps, measured_t, measured_xy, pushes, diagnostics = [], [], [], [], []
    foot_size = None
    marker_feet = {}
    last_markers = [-math.inf]

    def skip(topic, received):
        """Return True for marker arrays closer than MARKER_PERIOD to the last one read."""
        # Footprint markers only tell the feet's sides: a few per second are plenty.
        if not topic.endswith('plan_markers'):
            return False
        if received - last_markers[0] < MARKER_PERIOD:
            return True
        last_markers[0] = received
        return False

    for topic, received, msg in iter_bag_messages(bag_dir, skip=skip):
        name = topic.rsplit('/', 1)[-1]
        if name in topics:
            times, xy, _ = _path_arrays(msg)
            plans[topics[name]].append((_stamp(msg.header.stamp), times, xy))
        elif name == 'footsteps':
            times, xy, yaw = _path_arrays(msg)
            footsteps.append((_stamp(msg.header.stamp), times, xy, yaw))
        elif name == 'com_state':
            measured_t.append(_stamp(msg.header.stamp) or received)
            measured_xy.append((msg.pose.pose.position.x, msg.pose.pose.position.y))
        elif name == 'push':
            pushes.append((_stamp(msg.header.stamp) or received, msg.vector.x, msg.vector.y))
        elif name == 'diagnostics':
            for status in msg.status:
                if status.hardware_id not in ('bipedplan', ''):
                    continue
                bad = status.level >= 2 and 'not capturable' in status.message
                diagnostics.append((_stamp(msg.header.stamp) or received, bad))
        elif name == 'plan_markers':
            for marker in msg.markers:
                if marker.type == 1 and marker.ns == 'footsteps' and marker.scale.x > 0:
                    foot_size = foot_size or (marker.scale.x, marker.scale.y)
                    key = (round(marker.pose.position.x, 3), round(marker.pose.position.y, 3))
                    marker_feet[key] = 1 if marker.color.b > marker.color.r else -1
    diagnostics.sort(key=lambda d: d[0])
    return {
        'plans': plans, 'footsteps': footsteps,
        'measured': (np.array(measured_t), np.array(measured_xy).reshape(-1, 2)),
        'pushes': pushes, 'diagnostics': diagnostics,
        'foot_size': foot_size or (FOOT_LENGTH, FOOT_WIDTH),
        'marker_feet': [(x, y, side) for (x, y), side in marker_feet.items()],
    }


def view_limits(core, others, reach=1.0):
    """Return axis limits ``(low, high)`` [m] around ``core``, and whether anything is cut.

    ``core`` (the ZMP and the footholds, which the step limits keep bounded) is always
    shown; each of ``others`` (CoM, capture point, measured CoM) widens the view only while
    it stays within ``reach`` [m] of it, so a run that diverged does not squash the plan
    into a line.

    :param core: arrays of values (any shape; NaN ignored).
    :param others: arrays of values.
    :returns: ``(limits or None, clipped)``; limits are None when everything is empty.
    """
    def finite(arrays):
        """Return the finite values of ``arrays``, flattened into one array."""
        values = np.concatenate([np.ravel(np.asarray(a, dtype=float)) for a in arrays]
                                or [np.zeros(0)])
        return values[np.isfinite(values)]

    values = finite(core)
    others = [finite([a]) for a in others]
    others = [a for a in others if len(a)]
    if not len(values):
        if not others:
            return None, False
        values, others = others[0], others[1:]
    low, high = float(values.min()), float(values.max())
    clipped = False
    for other in others:
        if other.min() >= low - reach and other.max() <= high + reach:
            low, high = min(low, float(other.min())), max(high, float(other.max()))
        else:
            clipped = True
    pad = 0.08 * (high - low) + 0.03
    return (low - pad, high + pad), clipped


def _fit_aspect(xlim, ylim, ratio):
    """Widen ``xlim`` or ``ylim`` so that width / height = ``ratio`` at equal scales."""
    (x0, x1), (y0, y1) = xlim, ylim
    width, height = x1 - x0, y1 - y0
    if width < ratio * height:
        grow = (ratio * height - width) / 2
        x0, x1 = x0 - grow, x1 + grow
    else:
        grow = (width / ratio - height) / 2
        y0, y1 = y0 - grow, y1 + grow
    return (x0, x1), (y0, y1)


def _draw_foot(axis, x, y, yaw, side, size, executed):
    """Draw one footprint rectangle, filled if executed, dashed outline if planned."""
    from matplotlib.colors import to_rgba
    from matplotlib.patches import Rectangle
    from matplotlib.transforms import Affine2D

    length, width = size
    color = LEFT_COLOR if side > 0 else RIGHT_COLOR
    face = to_rgba(color, 0.35) if executed else 'none'
    patch = Rectangle((-length / 2, -width / 2), length, width, facecolor=face,
                      edgecolor=color, linestyle='-' if executed else '--', linewidth=1.2)
    patch.set_transform(Affine2D().rotate(yaw).translate(x, y) + axis.transData)
    axis.add_patch(patch)


def _mark_events(axis, pushes, spans, t0, label):
    """Shade not-capturable spans and draw push lines on a time axis."""
    for i, (start, end) in enumerate(spans):
        axis.axvspan(start - t0, max(end - t0, start - t0 + 0.01), color=NOT_CAPTURABLE_COLOR,
                     alpha=0.12, lw=0, label='not capturable' if label and i == 0 else None)
    for i, (t, _, _) in enumerate(pushes):
        axis.axvline(t - t0, color=PUSH_COLOR, lw=1.5, ls='-.',
                     label='push' if label and i == 0 else None)


def plot_bag(bag_dir, out_png):
    """Plot a recording of the planner (and robot) into ``out_png``; return the path.

    :raises FileNotFoundError: if ``bag_dir`` has no metadata.yaml.
    :raises ValueError: if the bag holds no reference, footstep or com_state message.
    """
    import matplotlib
    matplotlib.use('Agg', force=False)
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    data = read_bag(bag_dir)
    plans, footsteps = data['plans'], data['footsteps']
    measured_t, measured_xy = data['measured']
    if not any(plans.values()) and not footsteps and not len(measured_t):
        raise ValueError(f'{bag_dir}: no reference, footstep or com_state messages to plot')
    stamps = [p[0] for k in plans for p in plans[k]] + [f[0] for f in footsteps]
    t0 = min(stamps + list(measured_t[:1]))
    stitched = {k: break_gaps(*stitch_plans(v), sample_spacing(v)) for k, v in plans.items()}

    figure = plt.figure(figsize=(15, 9.5), constrained_layout=True)
    grid = figure.add_gridspec(2, 2, height_ratios=(1, 1.1))
    axes_t = [figure.add_subplot(grid[0, 0])]
    axes_t.append(figure.add_subplot(grid[0, 1], sharex=axes_t[0]))
    plane = figure.add_subplot(grid[1, :])
    spans = not_capturable_spans(data['diagnostics'])
    styles = {'zmp': ('ZMP', ZMP_COLOR), 'com': ('CoM', COM_COLOR),
              'dcm': ('capture point (DCM)', DCM_COLOR)}
    clipped = False
    for dim, axis in enumerate(axes_t):
        _mark_events(axis, data['pushes'], spans, t0, label=dim == 0)
        for key, (name, color) in styles.items():
            times, xy = stitched[key]
            if len(times):
                axis.plot(times - t0, xy[:, dim], color=color, lw=1.8,
                          label=f'{name}, executed plan', drawstyle='default')
            if plans[key]:
                _, last_t, last_xy = max(plans[key], key=lambda p: p[0])
                axis.plot(last_t - t0, last_xy[:, dim], color=color, lw=1.2, ls='--',
                          alpha=0.8, label='last plan, whole (dashed)' if key == 'zmp' else None)
        if len(measured_t):
            axis.plot(measured_t - t0, measured_xy[:, dim], color=MEASURED_COLOR, lw=0.9,
                      label='CoM, measured')
        limits, clip = view_limits(
            [stitched['zmp'][1][:, dim]] + [f[2][:, dim] for f in footsteps],
            [stitched['com'][1][:, dim], stitched['dcm'][1][:, dim], measured_xy[:, dim]]
            + [p[2][:, dim] for k in styles for p in plans[k][-1:]])
        clipped = clipped or clip
        if limits:
            axis.set_ylim(*limits)
        axis.set_ylabel(f'{"xy"[dim]} [m]')
        axis.set_xlabel(f'time since the first {"plan" if stamps else "state"} [s]')
        axis.grid(True, alpha=0.3)
    for t, vx, vy in data['pushes']:
        axes_t[0].annotate(f'push {math.hypot(vx, vy):.2f} m/s', (t - t0, 1.0),
                           xycoords=('data', 'axes fraction'), rotation=90, va='top',
                           ha='right', fontsize=7, color=PUSH_COLOR)
    axes_t[0].set_title('sagittal x against time')
    axes_t[1].set_title('lateral y against time')
    axes_t[0].legend(loc='lower right', fontsize=8, ncol=2)

    # The plane: executed footholds (each from the plan in force at its touchdown),
    # the last plan's future footholds dashed, CoM and ZMP paths, pushes as arrows.
    com_t, com_xy = stitched['com']
    keep = np.isfinite(com_t)
    com_t, com_xy = com_t[keep], com_xy[keep]
    if not len(com_t) and len(measured_t):
        com_t, com_xy = measured_t, measured_xy
    if footsteps:
        last_stamp, last_times, last_xy, last_yaw = max(footsteps, key=lambda f: f[0])
        hold_t, holds = stitch_plans([(stamp, times, np.column_stack((xy, yaw)))
                                      for stamp, times, xy, yaw in footsteps])
        executed = [(t, *h) for t, h in zip(hold_t, holds) if t < last_stamp]
        planned = [(t, p[0], p[1], a) for t, p, a in zip(last_times, last_xy, last_yaw)
                   if t >= last_stamp]
        for group, done in ((executed, True), (planned, False)):
            sides = foot_sides(group, com_t, com_xy, data['marker_feet'])
            for (t, x, y, yaw), side in zip(group, sides):
                _draw_foot(plane, x, y, yaw, side, data['foot_size'], executed=done)
    for key in ('zmp', 'com', 'dcm'):
        name, color = styles[key]
        times, xy = stitched[key]
        if len(times):
            plane.plot(xy[:, 0], xy[:, 1], color=color, lw=1.6 if key != 'dcm' else 1.0,
                       alpha=1.0 if key != 'dcm' else 0.7)
    if len(measured_t):
        plane.plot(measured_xy[:, 0], measured_xy[:, 1], color=MEASURED_COLOR, lw=0.8)
    for t, vx, vy in data['pushes']:
        if len(com_t):
            x = np.interp(t, com_t, com_xy[:, 0])
            y = np.interp(t, com_t, com_xy[:, 1])
            tip = (x + PUSH_ARROW_S * vx, y + PUSH_ARROW_S * vy)
            plane.annotate('', xy=tip, xytext=(x, y),
                           arrowprops={'arrowstyle': '-|>', 'color': PUSH_COLOR, 'lw': 2})
    plane_limits = []
    for dim in (0, 1):
        limits, clip = view_limits(
            [stitched['zmp'][1][:, dim]] + [f[2][:, dim] for f in footsteps],
            [stitched['com'][1][:, dim], stitched['dcm'][1][:, dim], measured_xy[:, dim]],
            reach=0.5)
        clipped = clipped or clip
        plane_limits.append(limits)
    if all(plane_limits):
        xlim, ylim = _fit_aspect(*plane_limits, ratio=3.4)
        plane.set_xlim(*xlim)
        plane.set_ylim(*ylim)
    plane.set_aspect('equal', adjustable='box')
    plane.set_xlabel('x [m]')
    plane.set_ylabel('y [m]')
    plane.grid(True, alpha=0.3)
    plane.set_title('footsteps and trajectories in the plane')
    plane.legend(handles=[
        Patch(facecolor=LEFT_COLOR, alpha=0.35, edgecolor=LEFT_COLOR, label='left foot'),
        Patch(facecolor=RIGHT_COLOR, alpha=0.35, edgecolor=RIGHT_COLOR, label='right foot'),
        Patch(facecolor='none', edgecolor='grey', ls='--', label='planned footstep'),
        Line2D([], [], color=ZMP_COLOR, label='ZMP'),
        Line2D([], [], color=COM_COLOR, label='CoM'),
        Line2D([], [], color=DCM_COLOR, alpha=0.7, label='capture point'),
        Line2D([], [], color=MEASURED_COLOR, lw=0.8, label='CoM, measured'),
        Line2D([], [], color=PUSH_COLOR, marker='>', ls='',
               label=f'push (arrow: {PUSH_ARROW_S:g} s of its velocity)'),
    ], loc='upper left', fontsize=8, ncol=4)

    n_plans = len(plans['zmp']) or len(footsteps)
    duration = max([t for _, ts, _ in plans['zmp'] for t in ts[-1:]] + list(measured_t[-1:])
                   + [t0]) - t0
    figure.suptitle(
        f'bipedplan recording {os.path.basename(os.path.normpath(bag_dir))}: '
        f'{n_plans} plans over {duration:.1f} s, {len(data["pushes"])} push(es), '
        f'{len(spans)} not-capturable span(s)'
        + (' - the measured CoM leaves the view' if clipped else ''), fontsize=13)
    _save(figure, out_png)
    plt.close(figure)
    return out_png


def _save(figure, out_png):
    """Save ``figure`` as PNG, creating the directory."""
    directory = os.path.dirname(os.path.abspath(out_png))
    os.makedirs(directory, exist_ok=True)
    figure.savefig(out_png, dpi=110)


def plot_plan_json(json_path, out_png):
    """Plot a ``bipedplan plan`` JSON (sagittal ZMP, CoM, DCM, CoM velocity); return the path.

    The file holds ``omega`` [1/s], ``alpha`` (per step), ``step_times`` [s], and sampled
    ``t`` [s], ``zmp``, ``com`` [m], ``com_velocity`` [m/s], maybe ``dcm`` [m]; without
    ``dcm`` the capture point is x_u = x_c + ẋ_c / ω. Two-column arrays are taken as
    (x, y).

    :raises KeyError: if ``t``, ``zmp`` or ``com`` is missing.
    """
    import matplotlib
    matplotlib.use('Agg', force=False)
    import matplotlib.pyplot as plt

    with open(json_path, encoding='utf-8') as stream:
        plan = json.load(stream)
    t = np.asarray(plan['t'], dtype=float)
    zmp = np.asarray(plan['zmp'], dtype=float)
    com = np.asarray(plan['com'], dtype=float)
    velocity = np.asarray(plan.get('com_velocity', np.gradient(com, t, axis=0)), dtype=float)
    omega = plan.get('omega')
    if 'dcm' in plan:
        dcm = np.asarray(plan['dcm'], dtype=float)
    elif omega:
        dcm = com + velocity / float(omega)
    else:
        dcm = None
    dims = 1 if zmp.ndim == 1 else zmp.shape[1]

    def column(values, dim):
        """Return coordinate ``dim`` of 2-D ``values``, or 1-D ``values`` as they are."""
        return values if values.ndim == 1 else values[:, dim]

    figure, axes = plt.subplots(dims + 1, 1, figsize=(11, 3.2 * (dims + 1)), sharex=True,
                                constrained_layout=True)
    step_times = [float(s) for s in plan.get('step_times', [])]
    for dim in range(dims):
        axis = axes[dim]
        axis.plot(t, column(zmp, dim), color=ZMP_COLOR, lw=1.8, label='ZMP')
        axis.plot(t, column(com, dim), color=COM_COLOR, lw=1.8, label='CoM')
        if dcm is not None:
            axis.plot(t, column(dcm, dim), color=DCM_COLOR, lw=1.3, ls='--',
                      label=r'capture point $x_u = x_c + \dot{x}_c/\omega$')
        for key, label, style in (('equivalent_zmp', 'equivalent ZMP (swing-compensated)', ':'),
                                  ('total_zmp_model', 'total ZMP, two-mass model', '-.')):
            if key in plan and len(plan[key]) == len(t):
                axis.plot(t, column(np.asarray(plan[key], dtype=float), dim), color='#8c564b',
                          lw=1.2, ls=style, label=label)
        footholds = np.asarray(plan.get('footholds', []), dtype=float)
        steps = np.asarray(plan.get('step_times', []), dtype=float)
        if dims == 1 and footholds.ndim == 1 and 0 < len(footholds) == len(steps):
            axis.plot(steps, footholds, ls='', marker='s', ms=6, color='black',
                      label='footholds at their step times')
        axis.set_ylabel(f'{"xy"[dim] if dims > 1 else "x (sagittal)"} [m]')
    axes[-1].plot(t, column(velocity, 0), color=COM_COLOR, lw=1.6,
                  label=r'CoM velocity $\dot{x}_c$')
    if dims > 1:
        axes[-1].plot(t, column(velocity, 1), color=COM_COLOR, lw=1.2, ls=':',
                      label=r'CoM velocity $\dot{y}_c$')
    axes[-1].set_ylabel('velocity [m/s]')
    axes[-1].set_xlabel('time [s]')
    for axis in axes:
        for i, s in enumerate(step_times):
            axis.axvline(s, color='grey', lw=0.8, ls=':',
                         label='step times' if i == 0 else None)
        axis.grid(True, alpha=0.3)
        axis.legend(loc='best', fontsize=8)
    alpha = plan.get('alpha', [])
    details = [f'ω = {float(omega):.3f} 1/s' if omega else None,
               f'{len(alpha)} steps' if alpha else None,
               f'T = {t[-1] - t[0]:.2f} s' if len(t) else None]
    if plan.get('capturable') is False:
        details.append('NOT capturable')
    figure.suptitle(f'bipedplan plan {plan.get("name") or os.path.basename(json_path)}: '
                    + ', '.join(d for d in details if d), fontsize=13)
    _save(figure, out_png)
    plt.close(figure)
    return out_png


def main(args):
    """Run ``bipedplan plot``: ``args.input`` (bag directory or JSON file), ``args.out``.

    :returns: 0 on success (the exit status).
    """
    if os.path.isdir(args.input):
        plot_bag(args.input, args.out)
    else:
        plot_plan_json(args.input, args.out)
    print(args.out)
    return 0
