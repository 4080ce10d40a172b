# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The axes of the robustness section: which imperfection each sweeps, and over which grid.

An :class:`Axis` turns a value along it into the robot of :mod:`..robot` (its
:class:`~..robot.Imperfections`) and the walk's pushes, and shows the value in its unit;
:data:`AXES` is the list the sweep of :mod:`.robustness` walks and the table and figure of
:mod:`.robustness_report` show, in that order. Kept apart from the sweep so that what is
measured can be read (and changed) without the search that measures it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .closed_loops import PUSH, ROBOT_DT
from ..robot import Imperfections

#: The combined axis at s = 1: every single axis at the end of its range.
COMBINED = {'omega_ratio': 0.2, 'delay': 0.1, 'lag': 0.1, 'noise': 0.005}


@dataclass(frozen=True)
class Axis:
    """One direction of the sweep: a grid from the ideal robot (first value) outwards."""

    key: str
    label: str
    kind: str                    # omega, delay, lag, noise, combined or push
    full: tuple[float, ...]      # grid of the full run
    quick: tuple[float, ...]     # grid of --quick
    compensate: bool = False     # delay compensated (control_delay = the true delay)
    compensate_lag: bool = False  # lag compensated (zmp_lag = the true lag; bipedplan)
    target: str = ''             # issue 13's target for bipedplan

    def imperfections(self, value: float, seed: int) -> Imperfections:
        """The robot at ``value`` of this axis (delays on the robot's period)."""
        def on_period(delay: float) -> float:
            return round(delay / ROBOT_DT) * ROBOT_DT

        if self.kind == 'omega':
            return Imperfections(omega_ratio=value)
        if self.kind == 'push':
            return Imperfections()
        if self.kind == 'delay':
            return Imperfections(delay=on_period(value))
        if self.kind == 'lag':
            return Imperfections(lag=value)
        if self.kind == 'noise':
            return Imperfections(position_noise=value, velocity_noise=10.0 * value, seed=seed)
        c = COMBINED
        return Imperfections(omega_ratio=1.0 + c['omega_ratio'] * value,
                             delay=on_period(c['delay'] * value), lag=c['lag'] * value,
                             position_noise=c['noise'] * value,
                             velocity_noise=10.0 * c['noise'] * value, seed=seed)

    def pushes(self, value: float) -> tuple:
        """The walk's push; on the push axis (dv_x, dv_x / 2) with dv_x = ``value``."""
        if self.kind == 'push':
            return ((PUSH[0], (value, 0.5 * value)),)
        return (PUSH,)

    @property
    def seeded(self) -> bool:
        """Whether the robot's noise (and so the seed) matters on this axis."""
        return self.kind in ('noise', 'combined')

    def show(self, value: float | None) -> str:
        """``value`` in this axis' unit."""
        if value is None:
            return 'n/a'
        if self.kind == 'omega':
            return f'{value:.3f}'
        if self.kind in ('delay', 'lag'):
            return f'{1e3 * value:.0f} ms'
        if self.kind == 'noise':
            return f'{1e3 * value:.2f} mm'
        if self.kind == 'push':
            return f'{value:.2f} m/s'
        return f's = {value:.2f}'


def _grid(start: float, stop: float, count: int) -> tuple[float, ...]:
    return tuple(float(v) for v in np.linspace(start, stop, count))


AXES = (
    Axis('omega_high', 'ω ratio above 1', 'omega', _grid(1.0, 1.2, 9), _grid(1.0, 1.2, 3),
         target='1.15'),
    Axis('omega_low', 'ω ratio below 1', 'omega', _grid(1.0, 0.8, 9), _grid(1.0, 0.8, 3),
         target='0.85'),
    Axis('delay', 'pure delay, not compensated', 'delay', _grid(0.0, 0.1, 11),
         _grid(0.0, 0.1, 3), target='20 ms'),
    Axis('delay_compensated', 'pure delay, compensated', 'delay', _grid(0.0, 0.1, 11),
         _grid(0.0, 0.1, 3), compensate=True, target='60 ms'),
    Axis('lag', 'first-order lag, not compensated', 'lag', _grid(0.0, 0.1, 11),
         _grid(0.0, 0.1, 3), target='50 ms'),
    Axis('lag_compensated', 'first-order lag, compensated (zmp_lag)', 'lag',
         _grid(0.0, 0.1, 11), _grid(0.0, 0.1, 3), compensate_lag=True, target='50 ms'),
    Axis('noise', 'state noise (σ, 10× in m/s)', 'noise', _grid(0.0, 0.005, 11),
         _grid(0.0, 0.005, 3), target='5 mm'),
    Axis('combined', 'all together, not compensated', 'combined', _grid(0.0, 1.0, 11),
         _grid(0.0, 1.0, 3)),
    Axis('combined_compensated', 'all together, compensated', 'combined', _grid(0.0, 1.0, 11),
         _grid(0.0, 1.0, 3), compensate=True, compensate_lag=True),
    Axis('push', 'push at 1.3 s (dv_x, dv_x / 2), ideal robot', 'push', _grid(0.1, 0.8, 8),
         _grid(0.1, 0.7, 3)),
)
"""The axes swept; ``combined`` at s: ω × (1 + 0.2 s), delay 100 s ms, lag 100 s ms, noise
5 s mm (and 50 s mm/s); ``push``: the walk's push scaled (its first value is the walk's)."""
