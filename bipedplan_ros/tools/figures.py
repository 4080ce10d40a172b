# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""The paper's figures for a solved scenario (``bipedplan plan --plot FILE.png``).

ZMP (continuous line) and CoM (dash-dot) against time as in Figs. 3 and 4, with the step
times marked; for a swing-leg scenario the three equivalent-ZMP panels of Fig. 6 (no
compensation, only the :math:`x_{swg}` term, with the :math:`\ddot x_{swg} z_{swg}` term),
each re-designed for its own equivalent ZMP. Drawn with matplotlib's Agg canvas: no window,
no global pyplot state.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .scenario import plan_scenario, ScenarioPlan

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

ZMP_COLOR = '#d62728'
COM_COLOR = '#1f77b4'
DCM_COLOR = '#9467bd'
EQ_COLOR = '#2ca02c'

#: The panels of Fig. 6: title and the kept terms of (23).
FIG6_PANELS = (
    ('no swing-foot compensation', ()),
    ('with the x_swg contribution', ('x_swing',)),
    ("with x_swg and x_swg'' z_swg",
     ('x_swing', 'x_swing_acceleration', 'z_swing_acceleration')),
)


def _figure(rows: int) -> tuple[Figure, np.ndarray]:
    """A figure of ``rows`` panels sharing the time axis, on an Agg canvas."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(8.0, 2.8 * rows), layout='constrained')
    FigureCanvasAgg(figure)
    return figure, figure.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]


def _steps(axis: Axes, plan: ScenarioPlan) -> None:
    """Grey vertical lines at the step times."""
    for t in plan.step_times:
        axis.axvline(t, color='0.75', lw=0.8, zorder=0)


def _lip_panel(axis: Axes, plan: ScenarioPlan, t: np.ndarray) -> None:
    """ZMP, CoM and capture point against time, as in Figs. 3 and 4."""
    axis.plot(t, plan.zmp(t), color=ZMP_COLOR, lw=1.8, label='ZMP')
    axis.plot(t, plan.com.com(t), color=COM_COLOR, lw=1.6, ls='-.', label='CoM')
    axis.plot(t, plan.com.x_u(t), color=DCM_COLOR, lw=1.0, ls=':', label='capture point x_u')
    _steps(axis, plan)
    axis.set_ylabel('x [m]')
    axis.grid(alpha=0.3)


def plot_plan(plan: ScenarioPlan, path: str | Path) -> Path:
    """Draw a solved scenario as the paper does and write it as PNG; return the path."""
    s = plan.scenario
    t = plan.sample_times()
    if s.swing is None:
        figure, axes = _figure(1)
        axis = axes[0]
        _lip_panel(axis, plan, t)
        lengths = ', '.join(f'{a:.3f}' for a in plan.alpha)
        axis.set_title(f'{s.name}: alpha = [{lengths}] m, omega = {plan.com.omega:.3f} 1/s, '
                       f'x(0) = ({s.position:g} m, {plan.com.com_velocity(s.t0):.3f} m/s)',
                       fontsize=9)
        # A diverging CoM (mismatched state) must not hide the ZMP: clip the view.
        zmp = plan.zmp(t)
        span = max(float(np.ptp(zmp)), 0.1)
        axis.set_ylim(float(zmp.min()) - 0.5 * span, float(zmp.max()) + 0.5 * span)
    else:
        figure, axes = _figure(len(FIG6_PANELS))
        for axis, (title, terms) in zip(axes, FIG6_PANELS):
            swing = dataclasses.replace(s.swing, terms=terms)
            panel = plan if tuple(s.swing.terms) == terms else plan_scenario(
                dataclasses.replace(s, swing=swing))
            _lip_panel(axis, panel, t)
            axis.plot(t, panel.driving_zmp(t), color=EQ_COLOR, lw=1.2, label='equivalent ZMP')
            mark = '  (this scenario)' if tuple(s.swing.terms) == terms else ''
            lengths = ', '.join(f'{a:.3f}' for a in panel.alpha)
            axis.set_title(f'{title}: alpha = [{lengths}] m{mark}', fontsize=9)
        axes[0].legend(loc='upper left', fontsize=8)
    axes[0].legend(loc='upper left', fontsize=8)
    axes[-1].set_xlabel('t [s]')
    path = Path(path)
    if path.parent and not path.parent.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    return path
