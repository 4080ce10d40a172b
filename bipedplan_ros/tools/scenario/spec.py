# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""The scenario file format: the paper's design problem as YAML, and its validated form.

A scenario is a mapping with these keys (units in brackets; ``config/scenarios/README.md``
has the same text with examples)::

    name: fig3_variable_length     # optional, default: the file name without .yaml
    description: free text         # optional
    model:                         # exactly one of com_height or omega
      com_height: 0.30             # [m] z_c > 0, omega = sqrt(gravity / com_height)
      gravity: 9.81                # [m/s^2] > 0, default 9.81
      omega: 5.7                   # [1/s] > 0, instead of com_height
    basis:
      kind: cubic                  # 'step' (Heaviside, point feet) or 'cubic' (Fig. 1)
      double_support: 0.2          # [s] cubic only: width of the window in which the ZMP
                                   # moves, centred in each step interval; default 0
    initial_state:
      time: 0.0                    # [s] t0, default 0
      position: 0.05               # [m] actual CoM position x_c(t0)
      velocity: 0.1                # [m/s] actual CoM velocity, or 'bounded': the velocity
                                   # that satisfies (4) for the (fixed) ZMP
    initial_zmp: 0.0               # [m] foothold under the ZMP before the first step
    steps:                         # step i spans [t_{i-1}, t_i], t_0 = initial_state.time
      - time: 0.4                  # [s] t_i, strictly increasing, > t0
        length: 0.3                # [m] alpha_i; when free: ignored (length) or fixed (time)
        free: length               # 'length', 'time' or absent (fixed)
        window: [0.1, 0.3]         # [s] cubic only: explicit window, inside [t_{i-1}, t_i]
        bounds: [-0.4, 0.4]        # [m] free length only: lower and upper bound on alpha_i
    constraints:                   # rows of C alpha = b, default [boundedness]
      - boundedness                # (4)/(17) from the actual initial state
      - final_velocity: {time: 1.2, value: 0.0}   # [s], [m/s]
      - final_position: {time: 1.2, value: 0.6}   # [s], [m]
      - total_distance: 0.6                       # [m] final ZMP position L
    nullspace:                     # spare degrees of freedom: at most one of
      k: 0.5                       # kernel coordinates of IV-B (a number or a list)
      v: [0.0, 0.0]                # the vector v of (20), one entry per free step
      cost:                        # minimise ||W (alpha - reference)||^2
        weights: [1.0, 1.0]        # positive, per free step (default 1)
        reference: [0.3, 0.3]      # [m] per free step (default 0)
    swing:                         # optional: swing-leg compensation (21)-(24), point feet
      body_mass: 54.0              # [kg] M > 0
      swing_mass: 6.0              # [kg] m >= 0
      apex: 0.05                   # [m] swing height
      height_profile: linear       # 'linear' (z'' = 0, IV-C) or 'bump' (z'' kept)
      end_time: 1.0                # [s] the foot comes to rest above the last foothold
      terms: [x_swing, x_swing_acceleration, z_swing_acceleration]  # kept terms of (23)
    output:
      duration: 2.0                # [s] sampled span after t0, default 2
      sample_period: 0.01          # [s] default 0.01

A number may also be written as a string that reads as one (YAML 1.1 reads ``1e-3`` as a
string). Magnitudes beyond these limits are refused as absurd: positions, lengths and
bounds [m] within :data:`~bipedplan_ros.core.constants.MAX_POSITION`, velocities [m/s]
within :data:`~bipedplan_ros.core.constants.MAX_SPEED`, times and durations [s] within
:data:`MAX_TIME`, ``omega`` up to :data:`MAX_OMEGA` (so ``com_height`` at least
``gravity / MAX_OMEGA**2``), ``gravity`` up to :data:`MAX_GRAVITY`, masses up to
:data:`MAX_MASS`.

With a free *time* only that one step is free and the only constraint is boundedness
((13), (15) and III-A.2). A free time moves the whole basis of its step (footnote 2).
With free lengths the fixed steps go into the offset :math:`p_0` and the design is
:math:`C\alpha = b` over the free lengths. :func:`~bipedplan_ros.tools.scenario.load_scenario`
raises :class:`~bipedplan_ros.exceptions.ScenarioError` naming the bad key and value.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

# Limits of a sensible scenario (positions and speeds: core.constants.MAX_POSITION/MAX_SPEED).
MAX_TIME = 1.0e4     # [s] |times| and durations (2.8 h: far beyond any walk a figure shows)
MAX_OMEGA = 1.0e3    # [1/s] LIP natural frequency (a CoM 10 um above the ground on Earth)
MAX_GRAVITY = 1.0e3  # [m/s^2] about 100 g
MAX_MASS = 1.0e6     # [kg] body and swing-leg masses


@dataclass(frozen=True)
class StepSpec:
    r"""One step of a scenario.

    Attributes:
        time: End :math:`t_i` of the step interval [s].
        length: :math:`\alpha_i` [m] (None for a free length).
        free: ``'length'``, ``'time'`` or None.
        window: The cubic double-support window [s], or None.
        bounds: (lower, upper) on a free length [m].
    """

    time: float
    length: float | None
    free: str | None = None
    window: tuple[float, float] | None = None
    bounds: tuple[float, float] = (-math.inf, math.inf)


@dataclass(frozen=True)
class SwingSpec:
    """The swing leg of a scenario (see :func:`~bipedplan_ros.core.swing.walking_swing`)."""

    body_mass: float
    swing_mass: float
    apex: float
    height_profile: str
    end_time: float
    terms: tuple[str, ...]


@dataclass(frozen=True)
class Scenario:
    """A validated scenario; see the module docstring for the meaning of every field."""

    name: str
    description: str
    omega: float
    com_height: float
    gravity: float
    basis: str
    double_support: float
    t0: float
    position: float
    velocity: float | None          # None: 'bounded'
    initial_zmp: float
    steps: tuple[StepSpec, ...]
    constraints: tuple[tuple[str, dict], ...]
    nullspace: dict = field(default_factory=dict)
    swing: SwingSpec | None = None
    duration: float = 2.0
    sample_period: float = 0.01

    @property
    def free_lengths(self) -> list[int]:
        """Indices of the steps whose length is designed."""
        return [i for i, s in enumerate(self.steps) if s.free == 'length']

    @property
    def free_time(self) -> int | None:
        """Index of the step whose time is designed, or None."""
        free = [i for i, s in enumerate(self.steps) if s.free == 'time']
        return free[0] if free else None
