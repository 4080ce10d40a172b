# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
r"""The state a replan starts from on a robot that is not the planner's LIP (issue 13).

Three corrections of the measured CoM state, each behind a parameter (all 0 by default: then
there is no estimator and a replan starts from the state as measured):

- ``zmp_lag`` :math:`\tau`: the robot's ZMP :math:`p_a` follows the reference through a
  first-order lag, :math:`\tau \dot p_a = p - p_a`. :math:`p_a` is tracked from the ZMP the
  plans committed, and the CoM stays bounded under the lagged ZMP iff the reference
  satisfies the boundedness constraint (4) for the capture point

  .. math:: x_u' = \xi + \omega\tau\,(\xi - p_a)

  (the integral of (4) over the lagged reference is :math:`\omega\tau p_a/(1 + \omega\tau)
  + x_u^*(p)/(1 + \omega\tau)`). Planning for :math:`x_u'` makes the lagged ZMP realise the
  plan's boundedness; the reference itself stays in the support.
- ``state_filter_time`` :math:`T_f`: a Luenberger observer of (CoM, velocity). Between two
  states the estimate is predicted in closed form on the LIP under the ZMP the robot applied
  (the last plan's at the previous state, held, through the lag); the measurement corrects
  it with gain :math:`1 - e^{-\Delta t/T_f}` (the first states are averaged). Measurement
  noise is averaged over ~:math:`T_f`; what the model does not predict (a push, a wrong
  :math:`\omega`) is followed within ~:math:`T_f`.
- ``omega_estimation_time`` :math:`T_\omega`: the robot's own natural frequency, identified
  by least squares from how the (estimated) velocity changes against the CoM-ZMP offset,
  :math:`\Delta v = \kappa\,\omega^2 (x - p_a)\,\Delta t`, :math:`\kappa = (\omega_r/\omega)^2`,
  with a memory of ~:math:`T_\omega` of walking (it forgets only as fast as the motion
  informs it: standing still, the estimate stays) and residuals far beyond the model's
  (pushes) down-weighted. A measured state equal to the one before, number for number (an
  estimator that froze, a robot held still while its plan walks on), is not a sample: no
  pendulum answers so, and taking it made the estimate fall to its floor within 0.2 s. The
  capture point is measured with it, :math:`\xi = x + v/\omega_r`, the filter predicts
  with it, and the planner plans with it (:class:`~.planner.Planner` makes its
  ``com_height`` :math:`g/\omega_r^2` whenever the estimate moved 2 % from the one in use).

  When ``zmp_lag`` tells no lag, the lag :math:`\tau` is identified with it (:class:`LagFit`):
  a lag not modelled makes the robot's pendulum look weaker (:math:`\kappa` biased low) and
  leaves the capture point uncorrected, which no :math:`\kappa` makes up for. The regression
  is run once per candidate lag, each with its own applied ZMP :math:`p_a`, on the same
  samples; the lag identified is the one whose regression leaves the least residual, and the
  correction of ``zmp_lag`` above, the filter's prediction and :math:`\kappa` are those of
  that lag. A lag that is told is used as told (identified as well, where it was right,
  the walks under noise ended off their goal more often).

The output is an *equivalent state*: the estimated position and the velocity whose capture
point on the model, :math:`x + v/\omega`, is :math:`x_u'` — the state of the model LIP, under
the reference applied at once, that is bounded exactly when the robot is.
"""

from __future__ import annotations

import math

import numpy as np

from .params import PlannerParams
from ..fast._jit import COMPILED, direct
from ..fast.estimator import estimator_arrays, estimator_update, S_HAS_ZMP, S_LAG, S_RATIO, S_ZMP0

# (Its arguments are numbers and the estimator's own arrays: :func:`~..fast._jit.direct`.)
_estimator_update = direct(estimator_update)

MAX_GAP = 0.1            # [s] a longer time between states restarts the estimate
EXCITATION = 0.05        # [m] CoM-ZMP offset of "walking": the unit of information of T_omega
PRIOR = 0.02             # [s] the lag prior's unit of walking (LAG_PRIOR_SCALE)
#: [s] the model's omega counts as this long of walking. (0.02 s, 10 states, let the first
#: 0.1-0.25 s of a walk under 2 mm / 2 cm/s of noise swing the estimate by 10-15 %, and the
#: plans with it: 15-20 new models and horizons per walk.)
OMEGA_PRIOR = 0.25
RATIO_RANGE = (0.7, 1.4)  # the natural frequency estimated stays within these of the model's
RESIDUAL_SCALE_TIME = 0.2  # [s] memory of the typical residual of the identification
OUTLIER = 3.0            # residuals beyond this many typical ones are down-weighted
RELATIVE = 1.0           # ... unless within this share of the prediction (a wrong omega)
#: [s] the ZMP lags the identification compares when ``zmp_lag`` tells none (:class:`LagFit`)
LAG_CANDIDATES = (0.0, 0.01, 0.02, 0.035, 0.05, 0.07, 0.1, 0.14, 0.2)
#: [s] a lag this long costs as much residual as PRIOR of walking whose ZMP moves at EXCITATION
#: / LAG_PRIOR_SCALE would add: the prior (no lag) decides until the walk tells, and then yields
LAG_PRIOR_SCALE = 0.2
#: [s/s] the lag in use moves at most this fast towards the one identified: a robot's lag stays,
#: a misfit that does not (the first steps, a ZMP committed but not applied) passes
LAG_RATE = 0.1

EstimatedState = tuple[np.ndarray, np.ndarray, np.ndarray]   # position, velocity, x_u


def committed_zmp(plan: object) -> tuple[float, float] | None:
    """[m] The ZMP ``plan`` commands at its own ``t0`` (None when it says nothing).

    From its transitions (closed form, on floats): the value after those complete by then, plus
    the part done of those under way (the cubic of Fig. 1; the step is done at once).
    """
    times = plan.transition_times
    values = plan.zmp_values
    if times is None or values is None:
        return None
    t = plan.t0
    d = plan.unit.d if plan.unit is not None else 0.0
    done = begun = 0
    for tk in times.tolist():       # (in time order: the complete ones come first)
        s = t - tk
        if s < 0.0 or (s == 0.0 and d > 0.0):      # (a step is done at its own time)
            break
        begun += 1
        if s >= d:
            done = begun
    x, y = values[done].tolist()
    if begun > done:
        rows = values[done:begun + 1].tolist()
        for k, tk in enumerate(times[done:begun].tolist()):
            c = (t - tk) / d
            u = c * c * (3.0 - 2.0 * c)
            x += u * (rows[k + 1][0] - rows[k][0])
            y += u * (rows[k + 1][1] - rows[k][1])
    return x, y


class StateEstimator:
    """The equivalent state of the measured ones (module docstring), one state at a time.

    Compiled (:func:`~bipedplan_ros.fast.estimator.estimator_update`, the same operations in
    the same order) unless ``compiled`` is false: then :class:`LagFit` and the Python below,
    which the tests compare it with.

    Args:
        params: The planner's parameters (``omega``, ``zmp_lag``, ``state_filter_time``,
            ``omega_estimation_time``).
        compiled: Run the compiled kernel (numba there) or the Python.
    """

    def __init__(self, params: PlannerParams, compiled: bool = COMPILED) -> None:
        self.omega = params.omega
        self.told_lag = params.zmp_lag
        self.lag = params.zmp_lag          # [s] the lag in use (identified with omega, if so)
        self.filter_time = params.state_filter_time
        self.memory = params.omega_estimation_time
        self.ratio = 1.0                   # the robot's natural frequency / the model's
        #: [s] the lags the identification compares (none without it)
        self.lags = (() if self.memory <= 0.0 else (self.told_lag,) if self.told_lag > 0.0
                     else LAG_CANDIDATES)
        self._arrays = None
        self._fit = None
        if compiled:
            w2 = self.omega * self.omega
            self._arrays = estimator_arrays(
                self.omega, self.filter_time, self.told_lag, self.memory, self.lags,
                (w2 * EXCITATION) ** 2, OMEGA_PRIOR, PRIOR, LAG_PRIOR_SCALE, LAG_RATE, RELATIVE,
                OUTLIER, RESIDUAL_SCALE_TIME, RATIO_RANGE)
        elif self.memory > 0.0:
            self._fit = LagFit(self.omega, self.told_lag, self.memory)
        self._t: float | None = None
        self._out: EstimatedState | None = None
        self._x = self._v = self._zmp = None
        self._measured: tuple[float, float, float, float] | None = None   # the last as measured
        self._count = 0
        self._consts: tuple[float, ...] | None = None

    @classmethod
    def wanted(cls, params: PlannerParams) -> bool:
        """Whether ``params`` ask for any correction (else there is no estimator)."""
        return (params.zmp_lag > 0.0 or params.state_filter_time > 0.0
                or params.omega_estimation_time > 0.0)

    def carries_over(self, params: PlannerParams) -> bool:
        """Whether this estimator is the one of ``params`` too (its model and settings)."""
        return (params.omega == self.omega and params.zmp_lag == self.told_lag
                and params.state_filter_time == self.filter_time
                and params.omega_estimation_time == self.memory)

    @property
    def applied_zmp(self) -> tuple[float, float] | None:
        """[m] The ZMP the robot is estimated to apply (None before a plan)."""
        if self._arrays is not None:
            state = self._arrays[0]
            return (float(state[S_ZMP0]), float(state[S_ZMP0 + 1])) if state[S_HAS_ZMP] else None
        return self._zmp

    def update(self, t: float, position: np.ndarray, velocity: np.ndarray,
               last: object | None, omega: float | None = None) -> EstimatedState:
        """The equivalent state at ``t`` of the measured ``(position, velocity)``.

        ``last`` is the plan in force since the previous state (None: none yet); ``omega`` the
        natural frequency planned with (the model's by default).
        """
        y0, y1 = position.tolist()
        u0, u1 = velocity.tolist()
        dt = t - self._t if self._t is not None else math.inf
        if dt == 0.0 and self._out is not None:
            return self._out                       # (the same state again: the same answer)
        zmp = committed_zmp(last) if last is not None else None
        w = self.omega if omega is None else omega
        measured = (y0, y1, u0, u1)
        frozen = measured == self._measured      # (not a sample of omega: module docstring)
        self._measured = measured
        if self._arrays is not None:
            state, candidates = self._arrays
            p0, p1 = zmp if zmp is not None else (0.0, 0.0)
            rows = _estimator_update(dt, not dt <= MAX_GAP or zmp is None, zmp is not None, p0,
                                     p1, y0, y1, u0, u1, w, frozen, state, candidates)
            self.lag, self.ratio = float(state[S_LAG]), float(state[S_RATIO])
            self._t = t
            self._out = rows[0], rows[1], rows[2]
            return self._out
        if not dt <= MAX_GAP or zmp is None or self._x is None:
            self._x, self._v, self._count = (y0, y1), (u0, u1), 1
            if zmp is not None and self._zmp is None:
                self._zmp = zmp
        else:
            self._step(dt, zmp, y0, y1, u0, u1, frozen)
        self._t = t
        self._out = self._equivalent(w)
        return self._out

    def _constants(self, dt: float) -> tuple[float, ...]:
        """(dt, omega, cosh, sinh, filter gain, lag decay) of a step of ``dt`` (kept while so)."""
        consts = self._consts
        w = self.omega * self.ratio
        if consts is None or consts[0] != dt or consts[1] != w:
            gain = 1.0 - math.exp(-dt / self.filter_time) if self.filter_time > 0.0 else 1.0
            keep = math.exp(-dt / self.told_lag) if self.told_lag > 0.0 else 0.0
            consts = (dt, w, math.cosh(w * dt), math.sinh(w * dt), gain, keep)
            self._consts = consts
        return consts

    def _step(self, dt: float, zmp: tuple[float, float], y0: float, y1: float, u0: float,
              u1: float, frozen: bool = False) -> None:
        """Predict over ``dt`` under the applied ZMP, correct with the measurement, identify.

        ``frozen``: the measurement is the one before (not a sample of the identification).
        """
        _, w, c, s, gain, keep = self._constants(dt)
        p0, p1 = zmp
        fit = self._fit
        if fit is not None:             # (the applied ZMP of every candidate lag: the one in use)
            a0, a1 = fit.applied(dt, p0, p1, self._zmp)
        elif self._zmp is not None and keep > 0.0:
            a0 = p0 + (self._zmp[0] - p0) * keep
            a1 = p1 + (self._zmp[1] - p1) * keep
        else:
            a0, a1 = p0, p1
        self._zmp = (a0, a1)
        (x0, x1), (v0, v1) = self._x, self._v
        if gain < 1.0:
            d0, d1 = x0 - a0, x1 - a1
            e0, e1 = a0 + c * d0 + s * v0 / w, a1 + c * d1 + s * v1 / w
            f0, f1 = w * s * d0 + c * v0, w * s * d1 + c * v1
            self._count += 1
            if self._count * gain < 1.0:          # (the first states: their average)
                gain = 1.0 / self._count
            n0, n1 = e0 + gain * (y0 - e0), e1 + gain * (y1 - e1)
            m0, m1 = f0 + gain * (u0 - f0), f1 + gain * (u1 - f1)
        else:
            n0, n1, m0, m1 = y0, y1, u0, u1
        if fit is not None and not frozen:
            fit.sample(dt, x0 + 0.5 * dt * v0, x1 + 0.5 * dt * v1, m0 - v0, m1 - v1)
            self.lag, self.ratio = fit.lag, fit.ratio
        self._x, self._v = (n0, n1), (m0, m1)

    def _equivalent(self, w: float) -> EstimatedState:
        """(position, velocity, capture point) of the LIP of ``w`` equivalent to the estimate."""
        (x0, x1), (v0, v1) = self._x, self._v
        w_robot = self.omega * self.ratio
        xi0, xi1 = x0 + v0 / w_robot, x1 + v1 / w_robot
        if self.lag > 0.0 and self._zmp is not None:
            k = w_robot * self.lag
            xi0 += k * (xi0 - self._zmp[0])
            xi1 += k * (xi1 - self._zmp[1])
        rows = np.array(((x0, x1), (w * (xi0 - x0), w * (xi1 - x1)), (xi0, xi1)))
        return rows[0], rows[1], rows[2]


class LagFit:
    r"""The robot's natural frequency and ZMP lag, identified together (module docstring).

    For each candidate lag :math:`\tau_k` the ZMP the robot would apply, :math:`p_a^k` (the
    committed ZMP through :math:`\tau_k`), and the least squares of
    :math:`\Delta v = \kappa\,\omega^2 (c - p_a^k)\,\Delta t` (:math:`c` the CoM at mid-step),
    all on the same samples with the same weights and forgetting, so that their residuals
    compare: that of candidate :math:`k` is, up to what they share, :math:`-S_{xy,k}^2 /
    S_{xx,k}`. The least (with the prior's cost of a lag, :data:`LAG_PRIOR_SCALE`) is refined by
    the parabola through it and its neighbours; the lag in use follows it at most at
    :data:`LAG_RATE`, and :math:`\kappa` and the applied ZMP are interpolated at the lag in
    use. A lag the parameters tell (``zmp_lag`` > 0) is the only candidate: then only
    :math:`\kappa` is identified, as by one regression.

    What it cannot tell from a lag: after a push the filtered state catches up with the robot
    over ~``state_filter_time`` while the ZMP already answers, which reads as a lag of a few
    tens of ms; walking washes it out within the memory, standing still keeps it (nothing
    informs the fit then). Skipping the samples after a push was tried: under noise it starved
    the fit.

    Args:
        omega: [1/s] the model's natural frequency.
        told: [s] ``zmp_lag``.
        memory: [s] ``omega_estimation_time``, the memory in walking time.
    """

    def __init__(self, omega: float, told: float, memory: float) -> None:
        self.lags = (told,) if told > 0.0 else LAG_CANDIDATES
        self.lag = told                  # [s] in use
        self.ratio = 1.0                 # the robot's natural frequency / the model's
        self._w2 = omega * omega
        unit = (self._w2 * EXCITATION) ** 2
        self._unit = unit                # information of a second of walking
        self._memory = memory
        count = len(self.lags)
        self._xx = [OMEGA_PRIOR * unit] * count    # regression sums (the prior: kappa = 1)
        self._xy = [OMEGA_PRIOR * unit] * count
        self._prior = [PRIOR * unit * (lag / LAG_PRIOR_SCALE) ** 2 for lag in self.lags]
        self._a0: list[float] = []       # each candidate's applied ZMP, x and y [m]
        self._a1: list[float] = []
        self._dt = math.nan
        self._decay: list[float] = []
        self._bracket = (0, 0.0)         # the lag in use: between candidates j and j + 1, u
        self._in_use = (0.0, 0.0)        # [m] the applied ZMP at that lag
        self._scale = 0.0                # typical residual [m/s]

    def applied(self, dt: float, p0: float, p1: float,
                start: tuple[float, float] | None) -> tuple[float, float]:
        """[m] The ZMP applied over the last ``dt`` under the committed ``(p0, p1)``.

        Every candidate's is advanced; the one returned is at the lag in use. ``start``: the
        applied ZMP before the first call (None: the committed one).
        """
        if dt != self._dt:
            self._dt = dt
            self._decay = [math.exp(-dt / lag) if lag > 0.0 else 0.0 for lag in self.lags]
        a0, a1 = self._a0, self._a1
        if not a0:
            s0, s1 = start if start is not None else (p0, p1)
            a0[:], a1[:] = [s0] * len(self.lags), [s1] * len(self.lags)
        for k, q in enumerate(self._decay):
            a0[k] = p0 + (a0[k] - p0) * q
            a1[k] = p1 + (a1[k] - p1) * q
        j, u = self._bracket
        if u == 0.0:
            self._in_use = (a0[j], a1[j])
        else:
            self._in_use = (a0[j] + u * (a0[j + 1] - a0[j]), a1[j] + u * (a1[j + 1] - a1[j]))
        return self._in_use

    def sample(self, dt: float, c0: float, c1: float, dv0: float, dv1: float) -> None:
        """One step's velocity change ``dv`` [m/s] with the CoM ``c`` [m] at mid-step.

        Its weight and the forgetting are those of the lag in use (as for one regression):
        residuals far beyond the typical one and the prediction (a push) count less.
        """
        w2dt = self._w2 * dt
        o0, o1 = c0 - self._in_use[0], c1 - self._in_use[1]
        phi0, phi1 = w2dt * o0, w2dt * o1
        kappa = self.ratio * self.ratio
        r0, r1 = dv0 - kappa * phi0, dv1 - kappa * phi1
        residual = math.sqrt(r0 * r0 + r1 * r1)
        size2 = phi0 * phi0 + phi1 * phi1
        scale = self._scale
        limit = max(RELATIVE * math.sqrt(size2), OUTLIER * scale)
        weight = 1.0 if residual <= limit else limit / residual
        self._scale = scale + (min(residual, 5.0 * scale + 1e-12) - scale) * min(
            1.0, dt / RESIDUAL_SCALE_TIME)
        info = size2 / dt
        keep = 1.0 - min(dt / self._memory * min(1.0, info / (self._unit * dt)), 1.0)
        xx, xy, a0, a1 = self._xx, self._xy, self._a0, self._a1
        cost = self._prior[:]
        kappas = [1.0] * len(xx)
        for k, (x, y) in enumerate(zip(a0, a1)):
            f0, f1 = w2dt * (c0 - x), w2dt * (c1 - y)
            sxx = keep * xx[k] + weight * ((f0 * f0 + f1 * f1) / dt)
            sxy = keep * xy[k] + weight * (f0 * dv0 + f1 * dv1) / dt
            xx[k], xy[k] = sxx, sxy
            if sxx > 0.0:
                kappas[k] = sxy / sxx
                cost[k] -= sxy * kappas[k]
        self._identified(cost, kappas, dt)

    def _identified(self, cost: list[float], kappas: list[float], dt: float) -> None:
        """The lag in use, towards the one of least ``cost`` (refined by a parabola); its ratio."""
        lags = self.lags
        k = min(range(len(cost)), key=cost.__getitem__)
        lag = lags[k]
        if 0 < k < len(lags) - 1:       # (the parabola through the best and its neighbours)
            t0, t1, t2 = lags[k - 1:k + 2]
            j0, j1, j2 = cost[k - 1:k + 2]
            den = (t0 - t1) * (t0 - t2) * (t1 - t2)
            curve = (t2 * (j1 - j0) + t1 * (j0 - j2) + t0 * (j2 - j1)) / den
            slope = (t2 * t2 * (j0 - j1) + t1 * t1 * (j2 - j0) + t0 * t0 * (j1 - j2)) / den
            if curve > 0.0:
                lag = min(max(-slope / (2.0 * curve), t0), t2)
        step = LAG_RATE * dt
        lag = min(max(lag, self.lag - step), self.lag + step)
        j, u = 0, 0.0
        if len(lags) > 1:
            while j < len(lags) - 2 and lags[j + 1] <= lag:
                j += 1
            u = (lag - lags[j]) / (lags[j + 1] - lags[j])
        self._bracket = (j, u)
        self.lag = lag
        kappa = kappas[j] + u * (kappas[j + 1] - kappas[j]) if u else kappas[j]
        lo, hi = RATIO_RANGE
        self.ratio = min(max(math.sqrt(kappa) if kappa > 0.0 else lo, lo), hi)
