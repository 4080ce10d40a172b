# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""A planned CoM/ZMP trajectory in both horizontal axes, evaluated in closed form."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, InitVar
import functools
import math
import numbers
from typing import Any, Callable
import weakref

import numpy as np

from .closed_form import ClosedForm
from .feet import PlanFeet, References
from ..core.basis import (ArrayLike, cubic_basis, cubic_coefficients, PiecewisePolynomial,
                          step_basis)
from ..core.footsteps import Footstep
from ..core.lip import LipTrajectory
from ..fast.feet import BUMP, QUINTIC
from ..fast.pieces import evaluate_pieces, first_bad_sample, lip_propagate
from ..fast.sampling import sample_references
from ..fast.unit import UnitTransition

#: [m, m/s] how close a state must be to a plan's trajectory for :meth:`Plan.from_state` to keep
#: its piece tables (rounding is ~1e-15; a ZMP that differs before the plan's start, by a
#: transition done within a control delay, shows as 1e-5 and more)
ON_TRAJECTORY = 1e-9


def zmp_polynomial(start: float, times: np.ndarray, targets: np.ndarray,
                   window: float) -> PiecewisePolynomial:
    """ZMP along one axis: ``start``, then moving to ``targets[k]`` from ``times[k]``.

    Each move is a Heaviside step (``window == 0``) or the cubic of Fig. 1 over
    ``[times[k], times[k] + window]``; moves must not overlap.
    """
    if times.size == 0:
        return PiecewisePolynomial.constant(start)
    values = np.concatenate([[start], targets])
    if window <= 0.0:
        if np.any(np.diff(times) <= 0.0):
            return _summed_transitions(start, times, np.diff(values), 0.0)
        return PiecewisePolynomial(times, values[1:, None], before=start)
    if np.any(times[1:] <= times[:-1] + window):
        # Touching or overlapping moves: superpose the unit transitions.
        return _summed_transitions(start, times, np.diff(values), window)
    k = times.size
    breaks = np.empty(2 * k)
    breaks[0::2] = times
    breaks[1::2] = times + window
    unit = cubic_coefficients(window)                 # the cubic of Fig. 1 on [0, d]
    coeffs = np.zeros((2 * k, unit.size))
    coeffs[0::2] = np.diff(values)[:, None] * unit
    coeffs[0::2, 0] += values[:-1]
    coeffs[1::2, 0] = values[1:]
    return PiecewisePolynomial(breaks, coeffs, before=start)


_FLOAT64 = np.dtype(np.float64)    # (native float64 arrays share it: an identity test)
_NO_TIMES, _NO_VALUES = np.zeros(0), np.zeros((0, 2))


@functools.lru_cache(maxsize=16)
def _sample_offsets(period: float, count: int) -> np.ndarray:
    """``period * arange(count)``, read-only (every replan samples its plan at the same period)."""
    out = period * np.arange(count)
    out.flags.writeable = False
    return out


def _summed_transitions(start: float, times: np.ndarray, jumps: np.ndarray,
                        window: float) -> PiecewisePolynomial:
    """``start + sum_k jumps[k] u(t - times[k])`` through the general algebra."""
    total = PiecewisePolynomial.constant(start, at=float(times[0]))
    for tk, jump in zip(times, jumps):
        unit = step_basis(tk) if window <= 0.0 else cubic_basis(tk, tk + window)
        total = total + unit * float(jump)
    return total


class _Footsteps:
    """The ``footsteps`` field of :class:`Plan`.

    A list of :class:`Footstep`, or None for "made from the footstep arrays (``_feet``, ``_sides``)
    when first read" (a replan's plan is mostly sampled, its records rarely read).
    """

    def __get__(self, plan: Any, owner: Any = None) -> Any:
        if plan is None:
            raise AttributeError('footsteps')       # (no default: a required field)
        steps = plan.__dict__['_footsteps']
        if steps is None:
            xy, yaws, times = plan._feet
            steps = [Footstep(p, y, side, t) for p, y, side, t in
                     zip(xy, yaws.tolist(), plan._sides, times.tolist())]
            plan.__dict__['_footsteps'] = steps
        return steps

    def __set__(self, plan: Any, steps: Any) -> None:
        plan.__dict__['_footsteps'] = steps


@dataclass
class Plan(ClosedForm, PlanFeet):
    """A plan from one measured state: ZMP, CoM and capture point on the horizon.

    ``zmp``, ``com``, ``com_velocity`` and ``dcm`` take an array of N absolute times [s]
    and return (N, 2) arrays (x, y) [m] or [m/s] in the world frame.
    """

    t0: float                       # [s] time of the measured state
    omega: float                    # [1/s]
    position: np.ndarray            # [m] measured CoM (2,)
    velocity: np.ndarray            # [m/s] measured CoM velocity (2,)
    zmp_x: PiecewisePolynomial | None
    zmp_y: PiecewisePolynomial | None
    footsteps: list[Footstep] = _Footsteps()  # footholds still to touch down, in order
    stance: list[Footstep]          # feet on the ground at t0
    capturable: bool                # boundedness (4) holds within the limits
    step_lengths: np.ndarray        # [m] planned foothold increments (n, 2), step frames
    horizon_end: float              # [s] time after which the ZMP is constant
    solve_time: float = 0.0         # [s] CPU time of the replan
    timing_adapted: bool = False    # the next touchdown was moved earlier (eq. (13))
    equivalent_zmp_x: PiecewisePolynomial | None = None  # body-CoM ZMP (23) when compensating
    equivalent_zmp_y: PiecewisePolynomial | None = None
    transition_times: np.ndarray | None = None  # [s] start of every ZMP transition (K,)
    zmp_values: np.ndarray | None = None        # [m] ZMP before and after each (K+1, 2)
    unit: UnitTransition | None = None
    # Caches of what the fields above give (not copied by dataclasses.replace).
    _traj: tuple[LipTrajectory, LipTrajectory] | None = field(default=None, repr=False,
                                                              init=False, compare=False)
    # (The last evaluation, held weakly: the result's lazy soles refer to the plan, and a
    # strong reference back would make every plan a reference cycle, freed only by the
    # garbage collector's passes.)
    _cache: tuple[Any, weakref.ref] | None = field(default=None, repr=False, init=False,
                                                   compare=False)
    # The piece tables (:mod:`bipedplan_ros.fast.pieces`) of the plan's own state: made by
    # the solve or at the first evaluation (or those of a plan this one is :meth:`from_state`
    # of, when its state is on their trajectory); False where they do not apply.
    _pieces: tuple | bool | None = field(default=None, repr=False, compare=False)
    # What a person reads (diagnostics, the replan service) is made on first use:
    # ``_summary() -> (margin, message)`` when they are not given; ``_feet``, the
    # footstep arrays, when the planner has them (a copy with other footsteps must pass
    # ``_feet=None``); ``footsteps=None`` with ``_feet`` and ``_sides``: the Footstep
    # records are made from the arrays when first read.
    _summary: Callable[[], tuple[float, str]] | None = field(default=None, repr=False,
                                                             compare=False)
    _feet: tuple[np.ndarray, np.ndarray, np.ndarray] | None = field(
        default=None, repr=False, compare=False)
    _sides: tuple[str, ...] | None = field(default=None, repr=False, compare=False)
    _schedules: tuple | None = field(default=None, repr=False, init=False, compare=False)
    # The feet on the ground at t0 by side, when the first swing lifts off [s], the swing
    # apex [m]: the soles' schedule (:meth:`feet`).
    ground: dict[str, Footstep] | None = field(default=None, repr=False, compare=False)
    first_lift: float = math.inf
    swing_height: float = 0.0
    margin: InitVar[float | None] = None   # [m] spare capture-point capacity (< 0: shortfall)
    message: InitVar[str | None] = None    # the step lengths, or why not capturable

    def __post_init__(self, margin: float | None, message: str | None) -> None:
        self._margin_value = margin
        self._message_value = message

    def _summarise(self) -> None:
        margin, message = self._summary() if self._summary is not None else (math.nan, '')
        if self._margin_value is None:
            self._margin_value = margin
        if self._message_value is None:
            self._message_value = message

    def evaluate(self, t: ArrayLike) -> dict[str, np.ndarray]:
        """ZMP, CoM, CoM velocity and capture point at times ``t >= t0``, all at once.

        Closed form from the transition structure (no piecewise-polynomial recursion),
        equal to the general core (:meth:`_general`) to rounding.

        Returns:
            dict with keys ``zmp``, ``com``, ``com_velocity``, ``dcm``, each (N, 2).

        Raises:
            ValueError: a time that is not a number or lies before ``t0`` (a plan says
                nothing about the past of its state), or times of more than one dimension.
        """
        cache = self._cache
        if cache is not None and cache[0] is t:
            out = cache[1]()
            if out is not None:
                return out
        tables = self._pieces
        if (tables and type(t) is np.ndarray and t.ndim == 1 and t.dtype is _FLOAT64
                and self.equivalent_zmp_x is None):
            # (The usual case, tables made with the plan: straight to the kernels, whose
            # signatures refuse a strided array: that one is converted below.)
            try:
                bad = first_bad_sample(t, self.t0 - 1e-12)
            except TypeError:
                bad = None
            if bad is not None:
                if bad >= 0:
                    self._check_times(t)        # (raises, naming the time)
                out = References(self._on_pieces(t, tables), lambda: self.feet(t))
                self._cache = (t, weakref.ref(out))
                return out
        arr = np.asarray(t, dtype=float)
        if arr.ndim > 1:
            raise ValueError(f'evaluation times must be a number or a 1-D array, got shape '
                             f'{arr.shape}')
        self._check_times(np.ascontiguousarray(arr.reshape(-1)))
        if not self._fast:
            out = {'zmp': self._general('zmp', arr), 'com': self._general('com', arr),
                   'com_velocity': self._general('com_velocity', arr),
                   'dcm': self._general('dcm', arr)}
        else:
            out = self._closed_form(arr)
        out = References(out, lambda: self.feet(arr))
        self._cache = (t, weakref.ref(out))
        return out

    def sample(self, t: np.ndarray) -> tuple | None:
        """The references a node publishes at times ``t``, in one compiled call.

        ``t``: 1-D C-contiguous float64, every time a number ``>= t0``. Returns
        ``(out, poses, support, foot_offsets_ns, flags)``: ``out`` (4, N, 2) ZMP, CoM, CoM
        velocity, capture point as :meth:`evaluate`; ``poses`` (2, N, 4) left and right sole
        x, y, z, yaw and ``support`` (2, N) 1.0 in support, as :meth:`feet`; the footholds'
        touchdowns after t0 [ns] and the flags of
        :func:`~bipedplan_ros.fast.sampling.sample_references` (whether they and all the
        numbers were finite). None where that call does not apply (swing compensation, no
        piece tables, a bad time): :meth:`evaluate` and :meth:`feet` then.

        Raises:
            ValueError: as :meth:`feet` (a plan made during a swing without ``ground``).
        """
        tables = self._pieces
        unit = self.unit
        if (tables is False or unit is None or self.equivalent_zmp_x is not None
                or type(t) is not np.ndarray or t.ndim != 1 or t.dtype is not _FLOAT64
                or not t.flags.c_contiguous or first_bad_sample(t, self.t0 - 1e-12) >= 0):
            return None
        start, xy, yaws, touchdowns, signs = self._sole_schedules()
        if tables:
            sources, breaks, starts, pm, t_ref = tables
            times, values = _NO_TIMES, _NO_VALUES     # (read only when tables are made)
        elif unit.w != self.omega:
            return None
        else:
            pm, times, values, breaks, starts, sources = self._table_arrays()
            t_ref = float(self.t0)
        n = t.shape[0]
        out = np.empty((4, n, 2))
        poses = np.empty((2, n, 4))
        support = np.empty((2, n))
        foot_offsets_ns = np.empty(touchdowns.shape[0], np.int64)
        try:
            flags = sample_references(
                float(self.t0), t, not tables, times, values, self.position, self.velocity,
                pm.consts, breaks, starts, sources, t_ref, start, xy, yaws, touchdowns, signs,
                float(self.first_lift), unit.d, float(self.swing_height), QUINTIC, BUMP, out,
                poses, support, foot_offsets_ns)
        except TypeError:                      # (a state given as another array type)
            return None
        if flags < 0:                          # (the tables do not apply: as evaluate does)
            self._pieces = False
            return None
        if not tables:
            self._pieces = (sources, breaks, starts, pm, t_ref)
        return out, poses, support, foot_offsets_ns, flags

    def from_state(self, t0: float, position: np.ndarray, velocity: np.ndarray) -> Plan:
        """The same ZMP from another state.

        ``(position, velocity)`` at ``t0`` (a state the planner predicted this plan's from, under
        the ZMP the plan keeps until its ``t0``). Margin, message and footsteps are this plan's.
        The piece tables of this plan are kept when that state is on their trajectory (to
        ON_TRAJECTORY: then the two trajectories are one; not where the ZMP the prediction used
        differs from this plan's before its ``t0``).
        """
        out = Plan.__new__(Plan)
        values = out.__dict__
        values.update(self.__dict__)   # (what does not depend on the state, lazy parts too)
        position = np.asarray(position, float)
        velocity = np.asarray(velocity, float)
        values.update(t0=float(t0), position=position, velocity=velocity,
                      _pieces=self._tables_through(float(t0), position, velocity), _traj=None,
                      _cache=None)
        return out

    def _tables_through(self, t0: float, position: np.ndarray,
                        velocity: np.ndarray) -> tuple | None:
        """This plan's piece tables if ``(position, velocity)`` at ``t0`` is on them, else None."""
        tables = self._pieces
        if not tables or position.shape != (2,) or velocity.shape != (2,):
            return None
        sources, breaks, starts, pm, t_ref = tables
        out = np.empty((4, 1, 2))
        try:
            evaluate_pieces(np.array([t0]), breaks, starts, t_ref, pm.consts, sources, out)
        except TypeError:
            return None
        x0, x1 = position.tolist()
        v0, v1 = velocity.tolist()
        (p0, p1), (w0, w1) = out[1, 0].tolist(), out[2, 0].tolist()
        if max(abs(p0 - x0), abs(p1 - x1), abs(w0 - v0), abs(w1 - v1)) <= ON_TRAJECTORY:
            return tables
        return None

    def _check_times(self, t: np.ndarray) -> None:
        """ValueError unless every time of ``t`` (1-D float64) is a number >= t0."""
        bad = first_bad_sample(t, self.t0 - 1e-12)
        if bad >= 0:
            what = 'not a number' if math.isnan(t[bad]) else f"before the plan's t0={self.t0!r}"
            raise ValueError(f'evaluation time t[{bad}]={t[bad]!r} is {what}')

    @property
    def _fast(self) -> bool:
        return self.unit is not None and self.equivalent_zmp_x is None

    def _general(self, what: str, t: np.ndarray) -> np.ndarray:
        """Evaluation through the general core (piecewise polynomials, LipTrajectory)."""
        if what == 'zmp':
            zx, zy = self.zmp_polynomials()
            return np.stack([zx(t), zy(t)], axis=-1)
        tx, ty = self._trajectories()
        fn = {'com': 'com', 'com_velocity': 'com_velocity', 'dcm': 'x_u'}[what]
        return np.stack([getattr(tx, fn)(t), getattr(ty, fn)(t)], axis=-1)

    def propagate(self, t0: float, position: ArrayLike, velocity: ArrayLike,
                  t: float) -> tuple[np.ndarray, np.ndarray]:
        """Exact LIP state at ``t`` from any state at ``t0`` under this plan's ZMP.

        What a robot whose ZMP follows the plan does, from wherever it really is.
        Returns (position (2,) [m], velocity (2,) [m/s]).
        """
        pos = np.asarray(position, dtype=float)
        vel = np.asarray(velocity, dtype=float)
        if not self._fast:
            zx, zy = self.zmp_polynomials()
            px = self.equivalent_zmp_x or zx
            py = self.equivalent_zmp_y or zy
            tx = LipTrajectory(self.omega, px, t0, pos[0], vel[0])
            ty = LipTrajectory(self.omega, py, t0, pos[1], vel[1])
            return (np.array([float(tx.com(t)), float(ty.com(t))]),
                    np.array([float(tx.com_velocity(t)), float(ty.com_velocity(t))]))
        t0, t = float(t0), float(t)
        if t >= t0 and pos.shape == vel.shape == (2,):    # (interval by interval: a delay's)
            out = np.empty((2, 2))
            try:
                lip_propagate(self.transition_times, self.zmp_values, self.unit.consts, t0, pos,
                              vel, t, out)
                return out[0], out[1]
            except TypeError:               # (not contiguous float64: as below)
                pass
        out = self._closed_form(np.array([t]), t0, pos, vel)
        return out['com'][0], out['com_velocity'][0]

    def zmp_polynomials(self) -> tuple[PiecewisePolynomial, PiecewisePolynomial]:
        """The desired ZMP per axis as piecewise polynomials (built on first use)."""
        if self.zmp_x is None:
            window = self.unit.d
            start = self.zmp_values[0]
            rest = self.zmp_values[1:]
            self.zmp_x = zmp_polynomial(float(start[0]), self.transition_times, rest[:, 0],
                                        window)
            self.zmp_y = zmp_polynomial(float(start[1]), self.transition_times, rest[:, 1],
                                        window)
        return self.zmp_x, self.zmp_y

    def _trajectories(self) -> tuple[LipTrajectory, LipTrajectory]:
        if self._traj is None:
            zx, zy = self.zmp_polynomials()
            px = self.equivalent_zmp_x or zx
            py = self.equivalent_zmp_y or zy
            self._traj = (
                LipTrajectory(self.omega, px, self.t0, self.position[0], self.velocity[0]),
                LipTrajectory(self.omega, py, self.t0, self.position[1], self.velocity[1]))
        return self._traj

    @property
    def walking(self) -> bool:
        """Steps remain to be taken."""
        return bool(self.footsteps)

    @property
    def boundedness_error(self) -> np.ndarray:
        """x_u(t0) - x_u*(t0; zmp) per axis [m]; zero when the CoM stays bounded."""
        tx, ty = self._trajectories()
        return np.array([tx.boundedness_error, ty.boundedness_error])

    def sample_times(self, period: float, settle: float = 0.5) -> np.ndarray:
        """Times from t0 to ``settle`` s after the last ZMP change, ``period`` apart [s].

        Raises:
            ValueError: ``period`` not a positive number, ``settle`` negative.
        """
        return _sample_offsets(period, self.sample_count(period, settle)) + self.t0

    def sample_count(self, period: float, settle: float = 0.5) -> int:
        """How many :meth:`sample_times` there are (ValueError as there)."""
        if not ((type(period) is float or isinstance(period, numbers.Real))
                and 0.0 < period < math.inf):
            raise ValueError(f'sample period must be a positive number [s], got {period!r}')
        if not ((type(settle) is float or isinstance(settle, numbers.Real))
                and 0.0 <= settle < math.inf):
            raise ValueError(f'settle must be a number >= 0 [s], got {settle!r}')
        end = max(self.horizon_end + settle, self.t0 + period)
        return int(math.floor((end - self.t0) / period + 1e-9)) + 1

    def zmp(self, t: ArrayLike) -> np.ndarray:
        """Desired (total) ZMP at times ``t`` [m], shape (N, 2)."""
        return self.evaluate(t)['zmp']

    def equivalent_zmp(self, t: ArrayLike) -> np.ndarray:
        """ZMP that drives the body CoM (eq. (23)); the total ZMP without compensation."""
        if self.equivalent_zmp_x is None:
            return self.zmp(t)
        t = np.asarray(t, dtype=float)
        return np.stack([self.equivalent_zmp_x(t), self.equivalent_zmp_y(t)], axis=-1)

    def com(self, t: ArrayLike) -> np.ndarray:
        """Desired CoM position at times ``t >= t0`` [m], shape (N, 2)."""
        return self.evaluate(t)['com']

    def com_velocity(self, t: ArrayLike) -> np.ndarray:
        """Desired CoM velocity at times ``t >= t0`` [m/s], shape (N, 2)."""
        return self.evaluate(t)['com_velocity']

    def dcm(self, t: ArrayLike) -> np.ndarray:
        """Desired capture point x_u = x_c + v_c/omega at times ``t >= t0`` [m], (N, 2)."""
        return self.evaluate(t)['dcm']


def _plan_margin(self: Plan) -> float:
    if self._margin_value is None:
        self._summarise()
    return self._margin_value


def _plan_message(self: Plan) -> str:
    if self._message_value is None:
        self._summarise()
    return self._message_value


def _instance_defaults() -> dict[str, Any]:
    """The instance dictionary of a plan before its required fields are set."""
    out = {'_margin_value': None, '_message_value': None}
    for f in dataclasses.fields(Plan):
        if f.default is not dataclasses.MISSING and f.name != 'footsteps':
            out[f.name] = f.default
    return out


_DEFAULTS = _instance_defaults()


def plan_fields(**fields: Any) -> dict[str, Any]:
    """The instance dictionary of a plan of ``fields`` (dataclass fields by name, none an InitVar).

    The others at their defaults, ``footsteps`` None (made from the footstep arrays when read):
    what ``Plan(...)`` would make, as :func:`plan_like` copies it.
    """
    out = dict(_DEFAULTS)
    out['_footsteps'] = None
    out.update(fields)
    return out


def plan_like(fields: dict[str, Any]) -> Plan:
    """A plan whose instance dictionary is a copy of ``fields`` (:func:`plan_fields`).

    Without the generated constructor's keyword-by-keyword assignments (every replan makes one:
    the fields its horizon fixes are copied at once, the caller sets the solve's).
    """
    plan = Plan.__new__(Plan)
    plan.__dict__.update(fields)
    return plan


# (Properties set after the dataclass is made, so that ``margin=`` and ``message=`` stay
# constructor keywords.)
Plan.margin = property(_plan_margin, doc='[m] spare capture-point capacity (< 0: shortfall)')
Plan.message = property(_plan_message, doc='The step lengths, or why the plan is not '
                                           'capturable.')
