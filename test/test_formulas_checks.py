# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The core's input checks where the fifth mutation run found them untested.

omega of (1) must be a positive finite number; states and times finite numbers, refused with
InvalidInput naming the bad one as the message says (test/RESULTS-mutation.md, fifth run).
"""

from __future__ import annotations

import math

import pytest

from bipedplan_ros.core.checks import (check_finite, check_initial_state, check_omega,
                                       check_state, require_finite)
from bipedplan_ros.exceptions import InvalidInput


def test_omega_is_a_positive_finite_number() -> None:
    """3.5 and 0.5 /s and the integer 4 are accepted (as floats); 0, -1, inf, nan, '3.5' not."""
    assert check_omega(3.5) == 3.5 and check_omega(0.5) == 0.5
    assert check_omega(4) == 4.0 and type(check_omega(4)) is float
    for bad in (0.0, -1.0, math.inf, -math.inf, math.nan, '3.5', None):
        with pytest.raises(InvalidInput, match='omega must be a positive finite number'):
            check_omega(bad)


def test_states_and_times_are_finite_numbers_named_when_not() -> None:
    """Finite values come back as floats; the first bad one is named, underscores as spaces."""
    assert require_finite(a=1, b=2.5) == (1.0, 2.5)
    assert check_state(0.1, -0.2) == (0.1, -0.2)
    assert check_initial_state(4, 1, 0, 0) == (4.0, 1.0, 0.0, 0.0)
    for value in ('x', None, math.nan, math.inf):
        with pytest.raises(InvalidInput, match=r'^CoM velocity must be a finite number, got '):
            check_state(0.0, value)
        with pytest.raises(InvalidInput, match=r'^t0 must be '):
            check_initial_state(3.5, value, 0.0, 0.0)
        with pytest.raises(InvalidInput, match=r'^x must be '):
            check_finite('x', value)
    with pytest.raises(InvalidInput, match=r'^t0 must be a number, got ' + repr('x')):
        check_finite('t0', 'x')
    with pytest.raises(InvalidInput, match=r'^t0 must be finite, got inf'):
        check_finite('t0', math.inf)
    with pytest.raises(InvalidInput, match=r'^CoM position must be a finite number, got nan'):
        check_state(math.nan, 0.0)
