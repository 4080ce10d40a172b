# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Physics checks of online plans, written from the paper, not from the planner's code.

Pure functions: each takes a :class:`~bipedplan_ros.Plan` (read through its public fields
and :meth:`~bipedplan_ros.Plan.evaluate`) and the parameters, and returns what is wrong (a
number or a list of sentences) for a test to assert on. What they check:

- :func:`compensation_error`: the total ZMP of the two-mass model, the moment balance (21)
  solved for :math:`x^{tot}_{zmp}` with the plan's body CoM (its acceleration by central
  differences of the planned velocity) and the swing foot (the plan's own references, or
  the one derived here by :func:`swings`), minus the desired ZMP the plan publishes;
- :func:`foot_reference_error`: the plan's swing-foot references against :func:`swings`;
- :func:`support_violation`: how far the desired ZMP leaves the convex hull of the soles
  (``FOOT_LENGTH`` x ``FOOT_WIDTH``) of the feet on the ground;
- :func:`touchdown_problems`: touchdowns closer than ``min_step_duration``, in the past;
- :func:`step_limit_problems`: foothold increments outside the step limits in the frame of
  the new foothold (feet never crossing), sides that do not alternate;
- :func:`convergence`: the CoM under the plan's ZMP (the equivalent ZMP (23) derived here
  when compensating) integrated by scipy's ``solve_ivp`` from the measured state: how far
  it is from the plan's CoM and how far its capture point ends from the final ZMP;
- :func:`plan_problems`: all of them.

The swing foot, as the planner documents it: a footstep's swing lifts off when the ZMP
transition before its touchdown has ended (that transition's time plus the double-support
window) and lands at its touchdown, from where that foot was, along the rest-to-rest
quintic of Fig. 5 (24) horizontally and the bump of
:func:`~bipedplan_ros.core.basis.bump_coefficients` vertically. Only the footsteps inside
the plan's horizon (their touchdowns are transitions of its ZMP) swing in it; after its
last transition the ZMP rests, and the later footsteps belong to later plans. Outside
swings no leg mass moves and the body is the LIP of the whole robot (the planner's model).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
import itertools
import math
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from bipedplan_ros.core.basis import bump_coefficients, quintic_coefficients
from bipedplan_ros.core.constants import FOOT_LENGTH, FOOT_WIDTH

P = np.polynomial.polynomial
SIDES = ('left', 'right')
TIME_TOL = 1e-9          # [s] two times this close are the same event (near t = 0)
#: Half the central-difference step of the body acceleration [s]: the planned velocity is
#: exact to ~1e-14 m/s, so the acceleration is good to ~1e-9 m/s^2.
FD_STEP = 1e-5
#: Step of the second differences of the planned foot positions [s] (a quintic: ~1e-6
#: m/s^2, which moves the total ZMP by ~1e-10 m).
FOOT_FD_STEP = 1e-4
COMPENSATION_TOL = 1e-6   # [m] total ZMP (21) against the desired one
FOOT_TOL = 1e-9           # [m] the plan's foot references against the derived swing
SUPPORT_TOL = 1e-9        # [m] ZMP beyond the support hull
CONVERGENCE_TOL = 1e-6    # [m] integrated CoM against the plan's over the horizon
#: [m] The capture-point error at t0 that the integrated capture point's distance from the
#: final ZMP at the horizon's end amounts to (that distance grows like e^{omega t}: it is
#: divided by e^{omega (T - t0)}); a bounded plan has it at rounding level.
BOUNDEDNESS_TOL = 1e-9


def time_tol(plan: Any) -> float:
    """[s] Two times of the plan this close are the same event.

    TIME_TOL, or a few roundings of its times when they are large (a stamp of 1.8e9 s has
    2.4e-7 s steps).
    """
    return max(TIME_TOL, 64.0 * float(np.spacing(abs(plan.t0) + 1.0)))


def window(params: Any) -> float:
    """[s] The double-support window: the ZMP's move at a touchdown (0 for point feet)."""
    if params.zmp_basis != 'cubic':
        return 0.0
    return params.double_support_ratio * params.step_duration


def other(side: str) -> str:
    """The other foot."""
    return 'right' if side == 'left' else 'left'


# ------------------------------------------------------------------------ the feet
def on_ground(plan: Any, feet: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The footholds by side at the plan's t0 (a swinging foot: where it lifted off).

    ``feet`` (default the plan's ``ground``, what the solve started from), and the foot whose
    touchdown the solve moved to t0 itself.

    That touchdown (the timing adaptation's earliest, once min_step_duration has passed
    since the one before, for a capture point the limits cannot absorb) is neither among
    the plan's footsteps (they touch down after t0) nor among the feet the solve started
    from: it is a transition at t0 after an earlier one, by the foot of the other side
    than the first footstep, onto its ZMP target. (A weight shift at t0 moves the ZMP onto
    that same foot, where it already is: nothing changes.)
    """
    out = dict(plan.ground if feet is None else feet)
    times = np.asarray(plan.transition_times, dtype=float)
    if not plan.footsteps:
        return out
    side = other(plan.footsteps[0].side)
    listed = np.array([f.touchdown_time for f in plan.footsteps])
    tol = time_tol(plan)
    for k in np.flatnonzero(np.abs(times - plan.t0) <= tol):
        if k == 0 or np.any(np.abs(listed - times[k]) <= tol):
            continue           # (a touchdown a rounding after t0 is still to come)
        target = np.asarray(plan.zmp_values[k + 1], dtype=float)
        if np.abs(target - out[side].position).max() > 1e-9:
            out[side] = out[side].moved(position=target, touchdown_time=float(times[k]))
    return out


@dataclass(frozen=True)
class Swing:
    """One swing of a foot: from ``start`` at ``lift`` [s] to ``end`` at ``land`` [s]."""

    side: str
    lift: float
    land: float
    start: np.ndarray      # (2,) [m]
    end: np.ndarray        # (2,) [m]
    yaw: float             # [rad] heading of the foothold it lands on

    @property
    def duration(self) -> float:
        """[s] Time in the air."""
        return self.land - self.lift


def horizon_steps(plan: Any) -> list:
    """The footsteps whose touchdowns are transitions of the plan's ZMP (a prefix)."""
    times = np.asarray(plan.transition_times, dtype=float)
    out = []
    for step in plan.footsteps:
        if not np.any(np.abs(times - step.touchdown_time) <= time_tol(plan)):
            break
        out.append(step)
    return out


def swings(plan: Any, params: Any, feet: Mapping[str, Any] | None = None) -> list[Swing]:
    """The swings of the plan's horizon (module docstring).

    From the feet on the ground (:func:`on_ground`).
    """
    feet = on_ground(plan, feet)
    times = np.asarray(plan.transition_times, dtype=float)
    d = window(params)
    where = {side: np.asarray(f.position, dtype=float) for side, f in feet.items()}
    out = []
    for step in horizon_steps(plan):
        land = float(step.touchdown_time)
        before = times[times < land - time_tol(plan)]
        previous = float(before.max()) if before.size else land - params.step_duration
        out.append(Swing(step.side, previous + d, land, where[step.side],
                         np.asarray(step.position, dtype=float), float(step.yaw)))
        where[step.side] = out[-1].end
    return out


def swing_state(plan_swings: list[Swing], apex: float, t: np.ndarray) -> dict[str, np.ndarray]:
    """The foot in the air at times ``t`` (N,).

    ``air`` (N,) bool, ``x``, ``x_acc`` (N, 2) [m, m/s^2], ``z``, ``z_acc`` (N,) [m, m/s^2]
    (zeros where no foot swings).

    Raises:
        AssertionError: two swings overlap (both feet in the air).
    """
    n = t.shape[0]
    out = {'air': np.zeros(n, bool), 'x': np.zeros((n, 2)), 'x_acc': np.zeros((n, 2)),
           'z': np.zeros(n), 'z_acc': np.zeros(n)}
    for sw in plan_swings:
        if sw.duration <= 1e-6:
            continue
        inside = (t > sw.lift) & (t < sw.land)
        assert not np.any(out['air'] & inside), f'two feet in the air at once ({sw})'
        s = t[inside] - sw.lift
        q = quintic_coefficients(sw.duration)
        z = bump_coefficients(sw.duration, apex)
        step = sw.end - sw.start
        out['air'] |= inside
        out['x'][inside] = sw.start + P.polyval(s, q)[:, None] * step
        out['x_acc'][inside] = P.polyval(s, P.polyder(q, 2))[:, None] * step
        out['z'][inside] = P.polyval(s, z)
        out['z_acc'][inside] = P.polyval(s, P.polyder(z, 2))
    return out


def planned_swing_state(plan: Any, t: np.ndarray) -> dict[str, np.ndarray]:
    """:func:`swing_state` from the plan's own foot references.

    Those are ``left_foot``, ``right_foot``, ``left_support``, ``right_support`` of
    :meth:`Plan.evaluate`; the accelerations by second differences.
    """
    h = FOOT_FD_STEP
    n = t.shape[0]
    out = {'air': np.zeros(n, bool), 'x': np.zeros((n, 2)), 'x_acc': np.zeros((n, 2)),
           'z': np.zeros(n), 'z_acc': np.zeros(n)}
    now, before, after = (plan.evaluate(np.ascontiguousarray(t + dt)) for dt in (0.0, -h, h))
    for side in SIDES:
        up = ~np.asarray(now[f'{side}_support'], bool)
        assert not np.any(out['air'] & up), 'two feet in the air at once (plan references)'
        foot = np.asarray(now[f'{side}_foot'])
        acc = (np.asarray(after[f'{side}_foot']) - 2 * foot
               + np.asarray(before[f'{side}_foot'])) / h**2
        out['air'] |= up
        out['x'][up], out['z'][up] = foot[up, :2], foot[up, 2]
        out['x_acc'][up], out['z_acc'][up] = acc[up, :2], acc[up, 2]
    return out


def foot_reference_error(plan: Any, params: Any, feet: Mapping[str, Any] | None = None,
                         period: float = 0.005) -> float:
    """[m] Largest distance between the plan's foot references and the derived feet.

    The feet of :func:`swings` (in the air along the swing, else on their foothold) over the
    plan's horizon; ``inf`` where they disagree on which foot is in the air.
    """
    feet = on_ground(plan, feet)
    plan_swings = swings(plan, params, feet)
    last = max([s.land for s in plan_swings], default=plan.t0)
    t = np.linspace(plan.t0, last, max(2, math.ceil((last - plan.t0) / period) + 1))
    t = away_from(t, np.array([x for s in plan_swings for x in (s.lift, s.land)]), 1e-7)
    if t.size == 0:
        return 0.0
    refs = plan.evaluate(np.ascontiguousarray(t))
    derived = swing_state(plan_swings, params.swing_height, t)
    worst = 0.0
    for side in SIDES:
        up = np.zeros(t.shape[0], bool)
        want = np.tile(np.append(np.asarray(feet[side].position, float), 0.0), (len(t), 1))
        for sw in plan_swings:
            if sw.side != side:
                continue
            want[t >= sw.land] = np.append(sw.end, 0.0)
            inside = (t > sw.lift) & (t < sw.land) & (sw.duration > 1e-6)
            up |= inside
            want[inside, :2], want[inside, 2] = derived['x'][inside], derived['z'][inside]
        if np.any(up != ~np.asarray(refs[f'{side}_support'], bool)):
            return math.inf
        worst = max(worst, float(np.abs(np.asarray(refs[f'{side}_foot']) - want).max(
            initial=0.0)))
    return worst


# ------------------------------------------------------------------- two masses (21)
def two_mass_zmp(body: np.ndarray, body_acc: np.ndarray, foot: np.ndarray,
                 foot_acc: np.ndarray, z: np.ndarray, z_acc: np.ndarray, body_mass: float,
                 swing_mass: np.ndarray, gravity: float, com_height: float) -> np.ndarray:
    r"""The total ZMP [m] of the body and the swing foot, by the moment balance (21).

    The body has mass M at height z_c, the swing foot mass m; per axis:

    .. math::

        -M z_c \ddot x_c = m z \ddot x_s - Mg(x_c - p) - mg(x_s - p) + m(p - x_s)\ddot z
        \;\Rightarrow\;
        p = \frac{M(g x_c - z_c \ddot x_c) + m(g x_s - z \ddot x_s + x_s \ddot z)}
                 {(M + m) g + m \ddot z}

    Shapes: positions and accelerations (N, 2), heights (N,), ``swing_mass`` (N,) (0 where
    no foot swings).
    """
    m = np.asarray(swing_mass, dtype=float)[:, None]
    zz, zacc = z[:, None], z_acc[:, None]
    numerator = (body_mass * (gravity * body - com_height * body_acc)
                 + m * (gravity * foot - zz * foot_acc + foot * zacc))
    return numerator / ((body_mass + m) * gravity + m * zacc)


def equivalent_zmp(zmp: np.ndarray, state: Mapping[str, np.ndarray], mass_ratio: float,
                   gravity: float) -> np.ndarray:
    r"""The ZMP that drives the body CoM, (23).

    :math:`p + \frac{m}{M}[(p - x_s)(1 + \ddot z/g) + \ddot x_s z/g]` during swings, ``zmp``
    (N, 2) elsewhere.
    """
    k = np.where(state['air'], mass_ratio, 0.0)[:, None]
    return zmp + k * ((zmp - state['x']) * (1.0 + state['z_acc'][:, None] / gravity)
                      + state['x_acc'] * state['z'][:, None] / gravity)


def event_times(plan: Any, params: Any, plan_swings: list[Swing]) -> np.ndarray:
    """[s] Where the ZMP or the swing foot may jump in value or acceleration."""
    times = np.asarray(plan.transition_times, dtype=float)
    return np.concatenate([times, times + window(params), [s.lift for s in plan_swings],
                           [s.land for s in plan_swings]])


def away_from(t: np.ndarray, events: np.ndarray, gap: float) -> np.ndarray:
    """The times of ``t`` farther than ``gap`` from every event."""
    if events.size == 0:
        return t
    return t[np.min(np.abs(t[:, None] - events[None, :]), axis=1) > gap]


def compensation_error(plan: Any, params: Any, feet: Mapping[str, Any] | None = None,
                       period: float = 0.005, references: bool = True) -> float:
    """[m] Largest distance of the total ZMP (21) from the desired ZMP.

    Over the plan's horizon (up to its last transition's end: later swings belong to later
    plans), from the plan's body CoM and its swing foot: the plan's own references
    (``references``) or the one of :func:`swings`.
    """
    plan_swings = swings(plan, params, feet)
    h = FD_STEP
    t = np.arange(plan.t0 + 2 * FOOT_FD_STEP, plan.horizon_end, period)
    t = away_from(t, event_times(plan, params, plan_swings), 3 * FOOT_FD_STEP)
    body = plan.com(t)
    acc = (plan.com_velocity(t + h) - plan.com_velocity(t - h)) / (2 * h)
    foot = (planned_swing_state(plan, t) if references
            else swing_state(plan_swings, params.swing_height, t))
    m = params.swing_leg_mass
    total = two_mass_zmp(body, acc, foot['x'], foot['x_acc'], foot['z'], foot['z_acc'],
                         params.total_mass - m, np.where(foot['air'], m, 0.0),
                         params.gravity, params.com_height)
    return float(np.abs(total - plan.zmp(t)).max(initial=0.0))


# ---------------------------------------------------------------------------- support
def sole_corners(position: np.ndarray, yaw: float) -> np.ndarray:
    """The four corners (4, 2) [m] of a sole centred at ``position``, heading ``yaw``."""
    c, s = math.cos(yaw), math.sin(yaw)
    local = 0.5 * np.array([[FOOT_LENGTH, FOOT_WIDTH], [-FOOT_LENGTH, FOOT_WIDTH],
                            [-FOOT_LENGTH, -FOOT_WIDTH], [FOOT_LENGTH, -FOOT_WIDTH]])
    return np.asarray(position, dtype=float) + local @ np.array([[c, s], [-s, c]])


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise hull vertices of 2-D ``points`` (Andrew's monotone chain)."""
    pts = sorted(map(tuple, np.asarray(points, dtype=float).tolist()))

    def cross(o: tuple, a: tuple, b: tuple) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple] = []
    upper: list[tuple] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0.0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0.0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def distance_outside(hull: np.ndarray, points: np.ndarray) -> np.ndarray:
    """[m] Largest distance of each point beyond an edge line of a convex polygon.

    For points (N, 2) and the counter-clockwise polygon ``hull``; <= 0 inside.
    """
    edge = np.roll(hull, -1, axis=0) - hull
    normal = np.stack([edge[:, 1], -edge[:, 0]], axis=1)      # outward for ccw
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    return np.max(np.einsum('nkj,kj->nk', points[:, None, :] - hull[None], normal), axis=1)


def soles_on_ground(plan_swings: list[Swing], feet: Mapping[str, Any],
                    t: float) -> list[np.ndarray]:
    """The corners of each sole on the ground at ``t``.

    A foot is in the air strictly between lift-off and landing, else on its last foothold.
    """
    out = []
    for side, foot in feet.items():
        position, yaw = np.asarray(foot.position, dtype=float), float(foot.yaw)
        up = False
        for sw in plan_swings:
            if sw.side != side:
                continue
            if sw.land <= t:
                position, yaw = sw.end, sw.yaw
            elif sw.lift < t and sw.duration > 1e-6:
                up = True
        if not up:
            out.append(sole_corners(position, yaw))
    return out


def support_violation(plan: Any, params: Any, feet: Mapping[str, Any] | None = None,
                      period: float = 0.005, until: float | None = None
                      ) -> tuple[float, float]:
    """How far, and when, the desired ZMP leaves the support: (distance [m], time [s]).

    The distance outside the convex hull of the soles on the ground, from t0 to ``until``
    (default 0.5 s after the horizon's end), sampled every ``period`` and at every event (<= 0:
    always inside).
    """
    feet = on_ground(plan, feet)
    plan_swings = swings(plan, params, feet)
    end = plan.horizon_end + 0.5 if until is None else until
    events = event_times(plan, params, plan_swings)
    t = np.unique(np.concatenate([
        np.linspace(plan.t0, end, max(2, math.ceil((end - plan.t0) / period) + 1)),
        events[(events >= plan.t0) & (events <= end)]]))
    zmp = plan.zmp(t)
    # The support changes only at lift-offs and landings: one hull per stretch between.
    marks = np.array(sorted({s.lift for s in plan_swings} | {s.land for s in plan_swings}))
    stretch = np.searchsorted(marks, t, side='left') * 2 + np.isin(t, marks)
    worst, when = -math.inf, float(plan.t0)
    for key in np.unique(stretch):
        here = stretch == key
        corners = soles_on_ground(plan_swings, feet, float(t[here][0]))
        assert corners, f'no foot on the ground at t = {t[here][0]}'
        dist = distance_outside(convex_hull(np.vstack(corners)), zmp[here])
        i = int(np.argmax(dist))
        if dist[i] > worst:
            worst, when = float(dist[i]), float(t[here][i])
    return worst, when


# ------------------------------------------------------------------ steps and timing
def touchdown_problems(plan: Any, params: Any,
                       feet: Mapping[str, Any] | None = None) -> list[str]:
    """What is wrong with the touchdown times, as sentences.

    One not after t0, or closer than ``min_step_duration`` to the touchdown before it (the
    feet's last one first).
    """
    feet = on_ground(plan, feet)
    problems = []
    landed = [f.touchdown_time for f in feet.values() if math.isfinite(f.touchdown_time)]
    times = [max(landed)] if landed else []
    for k, step in enumerate(plan.footsteps):
        if not step.touchdown_time > plan.t0:
            problems.append(f'footstep {k} touches down at {step.touchdown_time}, not after '
                            f't0 = {plan.t0}')
        times.append(step.touchdown_time)
    gaps = np.diff(times)
    for k in np.flatnonzero(gaps < params.min_step_duration - time_tol(plan)):
        problems.append(f'touchdowns at {times[k]:.6f} and {times[k + 1]:.6f} s are '
                        f'{gaps[k]:.6f} s apart, below min_step_duration = '
                        f'{params.min_step_duration}')
    return problems


def step_limit_problems(plan: Any, params: Any,
                        feet: Mapping[str, Any] | None = None) -> list[str]:
    """What is wrong with the footholds, as sentences.

    An increment from the foothold before (the other foot) outside the limits in the new
    foothold's frame — longer than ``max_step_length`` along its heading, or sideways (towards
    its own side) not within ``[min_step_width, max_step_width]`` (below the minimum the feet
    cross) — or two footsteps of the same side in a row.
    """
    feet = on_ground(plan, feet)
    problems: list[str] = []
    steps = list(plan.footsteps)
    if not steps:
        return problems
    prev_side = other(steps[0].side)
    prev = np.asarray(feet[prev_side].position, dtype=float)
    for k, step in enumerate(steps):
        if step.side == prev_side:
            problems.append(f'footstep {k} is a second {step.side} step in a row')
        c, s = math.cos(step.yaw), math.sin(step.yaw)
        d = np.asarray(step.position) - prev
        along, lateral = c * d[0] + s * d[1], -s * d[0] + c * d[1]
        lateral *= 1.0 if step.side == 'left' else -1.0
        if abs(along) > params.max_step_length + 1e-6:
            problems.append(f'footstep {k} is {along:.4f} m long (max_step_length = '
                            f'{params.max_step_length})')
        if not params.min_step_width - 1e-6 <= lateral <= params.max_step_width + 1e-6:
            problems.append(f'footstep {k} is {lateral:.4f} m wide (limits ['
                            f'{params.min_step_width}, {params.max_step_width}])')
        prev, prev_side = np.asarray(step.position), step.side
    return problems


# ------------------------------------------------------------------------ convergence
FIT_DEGREE = 12          # the ZMP on a piece between events is a polynomial of degree <= 9


def piece_polynomials(zmp: Any, a: float, b: float) -> list[np.polynomial.Polynomial]:
    """``zmp`` on the open piece ``(a, b)`` as one polynomial per axis.

    ``zmp``: t (N,) -> (N, 2); interpolated at Chebyshev points (exact for the planner's
    polynomials, up to degree FIT_DEGREE; checked at points in between).
    """
    k = np.arange(FIT_DEGREE + 1)
    nodes = 0.5 * (a + b) + 0.5 * (b - a) * np.cos((2 * k + 1) * np.pi / (2 * k.size))
    values = zmp(nodes)
    fits = [np.polynomial.Polynomial.fit(nodes, values[:, i], FIT_DEGREE) for i in range(2)]
    probe = a + (b - a) * np.array([0.013, 0.31, 0.5, 0.77, 0.991])
    error = np.abs(np.stack([f(probe) for f in fits], axis=1) - zmp(probe)).max()
    assert error < 1e-9, f'the ZMP on ({a}, {b}) is not a polynomial (fit error {error:.2e})'
    return fits


def integrate_com(zmp: Any, omega: float, t0: float, position: np.ndarray,
                  velocity: np.ndarray, breaks: np.ndarray, t_eval: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    r"""CoM and velocity of the LIP (1) by scipy, (N, 2) each at ``t_eval``.

    The LIP :math:`\ddot x = \omega^2 (x - p(t))` from ``(position, velocity)`` at ``t0``,
    ``t_eval`` sorted and >= t0: scipy's DOP853 restarted at every ``break`` (where ``zmp(t) ->
    (N, 2)`` may jump); on each piece the ZMP is read as its polynomial
    (:func:`piece_polynomials`).
    """
    cuts = np.unique(np.concatenate([[t0], breaks[(breaks > t0) & (breaks < t_eval[-1])],
                                     [t_eval[-1]]]))
    cuts = cuts[np.concatenate([np.diff(cuts) > TIME_TOL, [True]])]  # (no empty pieces)
    cuts[0] = t0
    y = np.concatenate([position, velocity]).astype(float)
    com, vel = np.full((len(t_eval), 2), np.nan), np.full((len(t_eval), 2), np.nan)
    w2 = omega**2
    for a, b in itertools.pairwise(cuts):
        px, py = piece_polynomials(zmp, a, b)

        def rhs(t: float, s: np.ndarray, px: Any = px, py: Any = py) -> np.ndarray:
            return np.array([s[2], s[3], w2 * (s[0] - px(t)), w2 * (s[1] - py(t))])

        inside = (t_eval >= a) & (t_eval <= b)
        ts = np.unique(np.append(t_eval[inside], b))
        sol = solve_ivp(rhs, (a, b), y, method='DOP853', rtol=1e-12, atol=1e-13, t_eval=ts)
        assert sol.success, sol.message
        keep = np.isin(ts, t_eval[inside])
        com[inside], vel[inside] = sol.y[:2, keep].T, sol.y[2:, keep].T
        y = sol.y[:, -1]
    assert np.isfinite(com).all() and np.isfinite(vel).all(), 'a sample outside the pieces'
    return com, vel


def convergence(plan: Any, params: Any, feet: Mapping[str, Any] | None = None,
                settle: float = 1.0) -> dict[str, float]:
    """The CoM integrated by :func:`integrate_com` from the plan's measured state.

    Under the ZMP that drives it (the plan's desired ZMP, or with swing compensation the
    equivalent ZMP (23) of :func:`equivalent_zmp` with the swings of :func:`swings`), up to
    ``settle`` s after the horizon's end, where the ZMP rests at ``p_f``:

    - ``plan``: [m] largest distance to the plan's CoM up to the horizon's end T;
    - ``divergence``: [m] |capture point - p_f| at T (from then on it grows like
      e^{omega t}: a bounded CoM has it 0);
    - ``boundedness``: [m] ``divergence`` e^{-omega (T - t0)}, the capture-point error at t0
      it amounts to;
    - ``offset``: [m] |CoM - p_f| at the end (the stable part, decaying like e^{-omega t}).
    """
    plan_swings = swings(plan, params, feet)
    m = params.swing_leg_mass
    ratio = m / (params.total_mass - m) if params.swing_compensation else 0.0

    def drive(t: np.ndarray) -> np.ndarray:
        zmp = plan.zmp(t)
        if ratio == 0.0:
            return zmp
        return equivalent_zmp(zmp, swing_state(plan_swings, params.swing_height, t), ratio,
                              params.gravity)

    omega = math.sqrt(params.gravity / params.com_height)
    end = plan.horizon_end + settle
    horizon = max(plan.horizon_end, plan.t0)
    t = np.unique(np.append(np.linspace(plan.t0, end, math.ceil((end - plan.t0) / 0.02) + 1),
                            horizon))
    com, vel = integrate_com(drive, omega, plan.t0, np.asarray(plan.position, dtype=float),
                             np.asarray(plan.velocity, dtype=float),
                             event_times(plan, params, plan_swings), t)
    final = plan.zmp(np.array([end]))[0]
    k = int(np.searchsorted(t, horizon))
    divergence = float(np.linalg.norm(com[k] + vel[k] / omega - final))
    return {'plan': float(np.abs(com[:k + 1] - plan.com(t[:k + 1])).max()),
            'divergence': divergence,
            'boundedness': divergence * math.exp(-omega * (horizon - plan.t0)),
            'offset': float(np.linalg.norm(com[-1] - final))}


# ------------------------------------------------------------------------- all of it
def plan_problems(plan: Any, params: Any, feet: Mapping[str, Any] | None = None, *,
                  converge: bool = True) -> list[str]:
    """Every physics check of this module on one plan, as sentences (empty: all hold).

    Touchdown spacing; step limits; the ZMP inside the support; the plan's swing-foot
    references; for a capturable plan, with swing compensation the two-mass ZMP (21) from
    those references and from the derived swing, and (with ``converge``) the CoM under an
    independent integrator: on the plan's CoM and converging to the final ZMP.
    """
    feet = on_ground(plan, feet)
    problems = touchdown_problems(plan, params, feet) + step_limit_problems(plan, params, feet)
    outside, when = support_violation(plan, params, feet)
    if outside > SUPPORT_TOL:
        problems.append(f'the ZMP is {outside:.3g} m outside the support at t = {when:.4f} s')
    error = foot_reference_error(plan, params, feet)
    if error > FOOT_TOL:
        problems.append(f'the planned swing foot is {error:.3g} m off the derived one')
    if params.swing_compensation and plan.capturable:   # (unbounded: km, no 1e-6 m left)
        for references in (True, False):
            error = compensation_error(plan, params, feet, references=references)
            if error > COMPENSATION_TOL:
                problems.append(f'the two-mass total ZMP (21) with the '
                                f'{"planned" if references else "derived"} swing foot is '
                                f'{error:.3g} m off the desired ZMP')
    if converge and plan.capturable:
        result = convergence(plan, params, feet)
        if result['plan'] > CONVERGENCE_TOL:
            problems.append(f'an independent integrator ends {result["plan"]:.3g} m from '
                            "the plan's CoM")
        if result['boundedness'] > BOUNDEDNESS_TOL:
            problems.append(f'the capture point ends {result["divergence"]:.3g} m from the '
                            f'final ZMP ({result["boundedness"]:.3g} m at t0): the CoM does '
                            f'not converge')
    return [f't0 = {plan.t0:.4f} s: {p}' for p in problems]


def run_problems(plans: list, params: Any, every: int = 20, converge_every: int = 200,
                 limit: int = 5) -> list[str]:
    """:func:`plan_problems` of the plans of a closed loop.

    Of every ``every``-th plan (and the last), the convergence of every ``converge_every``-th;
    touchdowns and step limits of every plan. Stops at ``limit`` problems.
    """
    problems: list[str] = []
    for k, plan in enumerate(plans):
        if k % every == 0 or k == len(plans) - 1:
            problems += plan_problems(plan, params, converge=k % converge_every == 0)
        else:
            problems += [f't0 = {plan.t0:.4f} s: {p}' for p in
                         touchdown_problems(plan, params) + step_limit_problems(plan, params)]
        if len(problems) >= limit:
            break
    return problems
