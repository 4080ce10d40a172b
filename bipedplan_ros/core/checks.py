# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Input checks of the core.

Each returns the values as floats or raises :class:`~bipedplan_ros.exceptions.InvalidInput` naming
the bad one.
"""

from __future__ import annotations

import math

from ..exceptions import InvalidInput


def check_finite(name: str, value: object) -> float:
    """``value`` as a float, or :class:`InvalidInput` naming it if it is not a finite number."""
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInput(f'{name} must be a number, got {value!r}') from None
    if not math.isfinite(number):
        raise InvalidInput(f'{name} must be finite, got {value!r}')
    return number


def check_omega(omega: float) -> float:
    """Return ``omega`` as a float after checking it is positive and finite."""
    if not (isinstance(omega, (int, float)) and math.isfinite(omega) and omega > 0.0):
        raise InvalidInput(f'omega must be a positive finite number, got {omega!r}')
    return float(omega)


def require_finite(**values: object) -> tuple[float, ...]:
    """The values as floats, or :class:`InvalidInput` naming the first that is not finite.

    Keyword names are the names used in the message (underscores read as spaces).
    """
    out = []
    for name, value in values.items():
        try:
            number = float(value)  # type: ignore[arg-type]
            ok = math.isfinite(number)
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise InvalidInput(f"{name.replace('_', ' ')} must be a finite number, "
                               f'got {value!r}')
        out.append(number)
    return tuple(out)


def check_state(position: float, velocity: float) -> tuple[float, float]:
    """Return a finite (position [m], velocity [m/s]) pair or raise naming the bad value."""
    return require_finite(CoM_position=position, CoM_velocity=velocity)  # type: ignore


def check_initial_state(omega: float, t0: float, position: float,
                        velocity: float) -> tuple[float, float, float, float]:
    """``(omega, t0, position, velocity)`` as floats, or InvalidInput naming the bad one."""
    omega = check_omega(omega)
    t0 = check_finite('t0', t0)
    position, velocity = check_state(position, velocity)
    return omega, t0, position, velocity
