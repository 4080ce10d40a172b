# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Pictures of a recording or a plan: ``bipedplan plot BAG_DIR_OR_JSON --out FILE.png``.

From a bag (:func:`plot_bag`, the data read by :mod:`.bag_data`): ZMP, CoM and capture
point (DCM) against time in x and y, and footprints with the CoM and ZMP paths in the
plane. The executed trajectory stitched from the per-cycle plans is drawn solid, the
measured ``com_state`` thin black, the measured centre of pressure (``measured_zmp``, the
humanoid's) thin cyan, the last plan whole dashed. Pushes (``push``) are marked as lines
and arrows, spans where the planner reported "not capturable" are shaded.

From a ``bipedplan plan`` JSON file (:func:`plot_plan_json`): the sagittal ZMP, CoM, DCM
and CoM velocity against time with the step boundaries.
"""

from __future__ import annotations

import math
import os
from typing import Any, Sequence

import numpy as np

from .bag_data import (break_gaps, executed_footholds, foot_sides, not_capturable_spans,
                       read_bag, read_plan_json, sample_spacing, stitch_plans)

__all__ = ['COM_COLOR', 'COP_COLOR', 'DCM_COLOR', 'LEFT_COLOR', 'MEASURED_COLOR',
           'NOT_CAPTURABLE_COLOR', 'PUSH_ARROW_S', 'PUSH_COLOR', 'RIGHT_COLOR', 'ZMP_COLOR',
           'main', 'plot_bag', 'plot_plan_json', 'view_limits']

LEFT_COLOR = '#1f77b4'
RIGHT_COLOR = '#ff7f0e'
ZMP_COLOR = '#d62728'
COM_COLOR = '#2ca02c'
DCM_COLOR = '#9467bd'
MEASURED_COLOR = 'black'
COP_COLOR = '#17becf'
PUSH_COLOR = '#e377c2'
NOT_CAPTURABLE_COLOR = '#d62728'
PUSH_ARROW_S = 1.0  # [s] a push's arrow in the plane is this long a time of its velocity

_STYLES = {'zmp': ('ZMP', ZMP_COLOR), 'com': ('CoM', COM_COLOR),
           'dcm': ('capture point (DCM)', DCM_COLOR)}


def view_limits(core: Sequence[Any], others: Sequence[Any],
                reach: float = 1.0) -> tuple[tuple[float, float] | None, bool]:
    """Return axis limits ``(low, high)`` [m] around ``core``, and whether anything is cut.

    ``core`` (the ZMP and the footholds, which the step limits keep bounded) is always
    shown; each of ``others`` (CoM, capture point, measured CoM) widens the view only while
    it stays within ``reach`` [m] of it, so a run that diverged does not squash the plan
    into a line.

    :param core: arrays of values (any shape; NaN ignored).
    :param others: arrays of values.
    :returns: ``(limits or None, clipped)``; limits are None when everything is empty.
    """
    def finite(arrays: Sequence[Any]) -> np.ndarray:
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


def _fit_aspect(xlim: tuple[float, float], ylim: tuple[float, float],
                ratio: float) -> tuple[tuple[float, float], tuple[float, float]]:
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


def _draw_foot(axis: Any, x: float, y: float, yaw: float, side: int,
               size: tuple[float, float], executed: bool) -> None:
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


def _mark_events(axis: Any, pushes: Sequence[tuple], spans: Sequence[tuple], t0: float,
                 label: bool) -> None:
    """Shade not-capturable spans and draw push lines on a time axis."""
    for i, (start, end) in enumerate(spans):
        axis.axvspan(start - t0, max(end - t0, start - t0 + 0.01), color=NOT_CAPTURABLE_COLOR,
                     alpha=0.12, lw=0, label='not capturable' if label and i == 0 else None)
    for i, (t, _, _) in enumerate(pushes):
        axis.axvline(t - t0, color=PUSH_COLOR, lw=1.5, ls='-.',
                     label='push' if label and i == 0 else None)


def _draw_time_axes(axes_t: list, data: dict, stitched: dict, spans: list, t0: float,
                    stamps: list) -> bool:
    """Draw x and y against time; return whether the measured CoM leaves the view."""
    plans, footsteps = data['plans'], data['footsteps']
    measured_t, measured_xy = data['measured']
    clipped = False
    for dim, axis in enumerate(axes_t):
        _mark_events(axis, data['pushes'], spans, t0, label=dim == 0)
        for key, (name, color) in _STYLES.items():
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
        cop_t, cop_xy = data['measured_zmp']
        if len(cop_t):
            axis.plot(cop_t - t0, cop_xy[:, dim], color=COP_COLOR, lw=1.0,
                      label='CoP, measured')
        limits, clip = view_limits(
            [stitched['zmp'][1][:, dim]] + [f[2][:, dim] for f in footsteps],
            [stitched['com'][1][:, dim], stitched['dcm'][1][:, dim], measured_xy[:, dim]]
            + [p[2][:, dim] for k in _STYLES for p in plans[k][-1:]])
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
    return clipped


def _draw_footprints(plane: Any, data: dict, com_t: np.ndarray, com_xy: np.ndarray) -> None:
    """The executed footholds (each from the plan in force at its touchdown) filled.

    The last plan's future footholds dashed.
    """
    footsteps = data['footsteps']
    if not footsteps:
        return
    last_stamp, last_times, last_xy, last_yaw = max(footsteps, key=lambda f: f[0])
    executed = executed_footholds(footsteps)
    planned = [(t, p[0], p[1], a) for t, p, a in zip(last_times, last_xy, last_yaw)
               if t >= last_stamp]
    for group, done in ((executed, True), (planned, False)):
        sides = foot_sides(group, com_t, com_xy, data['marker_feet'])
        for (t, x, y, yaw), side in zip(group, sides):
            _draw_foot(plane, x, y, yaw, side, data['foot_size'], executed=done)


def _draw_plane(plane: Any, data: dict, stitched: dict) -> bool:
    """Footsteps, CoM and ZMP paths, pushes as arrows in the plane.

    Return whether the measured CoM leaves the view.
    """
    measured_t, measured_xy = data['measured']
    com_t, com_xy = stitched['com']
    keep = np.isfinite(com_t)
    com_t, com_xy = com_t[keep], com_xy[keep]
    if not len(com_t) and len(measured_t):
        com_t, com_xy = measured_t, measured_xy
    _draw_footprints(plane, data, com_t, com_xy)
    for key in ('zmp', 'com', 'dcm'):
        times, xy = stitched[key]
        if len(times):
            plane.plot(xy[:, 0], xy[:, 1], color=_STYLES[key][1],
                       lw=1.6 if key != 'dcm' else 1.0, alpha=1.0 if key != 'dcm' else 0.7)
    if len(measured_t):
        plane.plot(measured_xy[:, 0], measured_xy[:, 1], color=MEASURED_COLOR, lw=0.8)
    cop_t, cop_xy = data['measured_zmp']
    if len(cop_t):
        plane.plot(cop_xy[:, 0], cop_xy[:, 1], color=COP_COLOR, lw=0.6, alpha=0.7)
    for t, vx, vy in data['pushes']:
        if len(com_t):
            x = np.interp(t, com_t, com_xy[:, 0])
            y = np.interp(t, com_t, com_xy[:, 1])
            tip = (x + PUSH_ARROW_S * vx, y + PUSH_ARROW_S * vy)
            plane.annotate('', xy=tip, xytext=(x, y),
                           arrowprops={'arrowstyle': '-|>', 'color': PUSH_COLOR, 'lw': 2})
    clipped, plane_limits = False, []
    half = 0.5 * max(data['foot_size'])     # a footprint reaches this far from its centre
    for dim in (0, 1):
        limits, clip = view_limits(
            [stitched['zmp'][1][:, dim]] + [f[2][:, dim] + sign * half
                                            for f in data['footsteps'] for sign in (-1, 1)],
            [stitched['com'][1][:, dim], stitched['dcm'][1][:, dim], measured_xy[:, dim]],
            reach=0.5)
        clipped = clipped or clip
        plane_limits.append(limits)
    if all(plane_limits):
        xlim, ylim = _fit_aspect(*plane_limits, ratio=3.4)
        plane.set_xlim(*xlim)
        plane.set_ylim(*ylim)
    _finish_plane(plane, cop=len(cop_t) > 0)
    return clipped


def _finish_plane(plane: Any, cop: bool = False) -> None:
    """Aspect, labels, grid, title and legend of the plane (with the CoP's line if drawn)."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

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
        *([Line2D([], [], color=COP_COLOR, lw=0.8, label='CoP, measured')] if cop else []),
        Line2D([], [], color=PUSH_COLOR, marker='>', ls='',
               label=f'push (arrow: {PUSH_ARROW_S:g} s of its velocity)'),
    ], loc='upper left', fontsize=8, ncol=4)


def plot_bag(bag_dir: str, out_png: str) -> str:
    """Plot a recording of the planner (and robot) into ``out_png``; return the path.

    :raises FileNotFoundError: if ``bag_dir`` has no metadata.yaml.
    :raises ValueError: if the bag holds no reference, footstep or com_state message.
    """
    import matplotlib
    matplotlib.use('Agg', force=False)
    import matplotlib.pyplot as plt

    data = read_bag(bag_dir)
    plans, footsteps = data['plans'], data['footsteps']
    measured_t, _ = data['measured']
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
    clipped = _draw_time_axes(axes_t, data, stitched, spans, t0, stamps)
    clipped = _draw_plane(plane, data, stitched) or clipped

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


def _save(figure: Any, out_png: str) -> None:
    """Save ``figure`` as PNG, creating the directory."""
    directory = os.path.dirname(os.path.abspath(out_png))
    os.makedirs(directory, exist_ok=True)
    figure.savefig(out_png, dpi=110)


def _column(values: np.ndarray, dim: int) -> np.ndarray:
    """Return coordinate ``dim`` of 2-D ``values``, or 1-D ``values`` as they are."""
    return values if values.ndim == 1 else values[:, dim]


def _draw_plan_position(axis: Any, plan: dict, dim: int, dims: int, t: np.ndarray,
                        arrays: dict) -> None:
    """ZMP, CoM, DCM (and the swing-compensated ZMPs, footholds) of coordinate ``dim``."""
    axis.plot(t, _column(arrays['zmp'], dim), color=ZMP_COLOR, lw=1.8, label='ZMP')
    axis.plot(t, _column(arrays['com'], dim), color=COM_COLOR, lw=1.8, label='CoM')
    if arrays['dcm'] is not None:
        axis.plot(t, _column(arrays['dcm'], dim), color=DCM_COLOR, lw=1.3, ls='--',
                  label=r'capture point $x_u = x_c + \dot{x}_c/\omega$')
    for key, label, style in (('equivalent_zmp', 'equivalent ZMP (swing-compensated)', ':'),
                              ('total_zmp_model', 'total ZMP, two-mass model', '-.')):
        if key in plan and len(plan[key]) == len(t):
            axis.plot(t, _column(np.asarray(plan[key], dtype=float), dim), color='#8c564b',
                      lw=1.2, ls=style, label=label)
    footholds = np.asarray(plan.get('footholds', []), dtype=float)
    steps = np.asarray(plan.get('step_times', []), dtype=float)
    if dims == 1 and footholds.ndim == 1 and 0 < len(footholds) == len(steps):
        axis.plot(steps, footholds, ls='', marker='s', ms=6, color='black',
                  label='footholds at their step times')
    axis.set_ylabel(f'{"xy"[dim] if dims > 1 else "x (sagittal)"} [m]')


def plot_plan_json(json_path: str, out_png: str) -> str:
    """Plot a ``bipedplan plan`` JSON (sagittal ZMP, CoM, DCM, CoM velocity); return the path.

    The file holds ``omega`` [1/s], ``alpha`` (per step), ``step_times`` [s], and sampled
    ``t`` [s], ``zmp``, ``com`` [m], ``com_velocity`` [m/s], maybe ``dcm`` [m]; without
    ``dcm`` the capture point is x_u = x_c + ẋ_c / ω. Two-column arrays are taken as
    (x, y).

    :raises ValueError: if the file is not such a JSON (invalid, or without ``t``, ``zmp``
        or ``com``); for a scenario YAML it says to run ``bipedplan plan`` first.
    :raises OSError: if the file cannot be read.
    """
    import matplotlib
    matplotlib.use('Agg', force=False)
    import matplotlib.pyplot as plt

    plan = read_plan_json(json_path)
    t = np.asarray(plan['t'], dtype=float)
    arrays = {'zmp': np.asarray(plan['zmp'], dtype=float),
              'com': np.asarray(plan['com'], dtype=float)}
    velocity = np.asarray(plan.get('com_velocity', np.gradient(arrays['com'], t, axis=0)),
                          dtype=float)
    omega = plan.get('omega')
    if 'dcm' in plan:
        arrays['dcm'] = np.asarray(plan['dcm'], dtype=float)
    else:
        arrays['dcm'] = arrays['com'] + velocity / float(omega) if omega else None
    dims = 1 if arrays['zmp'].ndim == 1 else arrays['zmp'].shape[1]

    figure, axes = plt.subplots(dims + 1, 1, figsize=(11, 3.2 * (dims + 1)), sharex=True,
                                constrained_layout=True)
    for dim in range(dims):
        _draw_plan_position(axes[dim], plan, dim, dims, t, arrays)
    axes[-1].plot(t, _column(velocity, 0), color=COM_COLOR, lw=1.6,
                  label=r'CoM velocity $\dot{x}_c$')
    if dims > 1:
        axes[-1].plot(t, _column(velocity, 1), color=COM_COLOR, lw=1.2, ls=':',
                      label=r'CoM velocity $\dot{y}_c$')
    axes[-1].set_ylabel('velocity [m/s]')
    axes[-1].set_xlabel('time [s]')
    for axis in axes:
        for i, s in enumerate(float(s) for s in plan.get('step_times', [])):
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


def main(args: Any) -> int:
    """Run ``bipedplan plot``: ``args.input`` (bag directory or JSON file), ``args.out``.

    :returns: 0 on success (the exit status).
    """
    if os.path.isdir(args.input):
        plot_bag(args.input, args.out)
    else:
        plot_plan_json(args.input, args.out)
    print(args.out)
    return 0
