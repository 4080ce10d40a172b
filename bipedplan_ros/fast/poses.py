# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Poses written into a serialized ``nav_msgs/Path`` in place, in one compiled call.

:func:`write_poses` is what :meth:`bipedplan_ros.ros.paths.CdrPath.write` writes of every pose:
its stamp, position and heading, through the strided views of the message buffer (``sec``,
``nanosec`` and the seven numbers of a pose; the first pose, padded differently, has views of
its own). The views are not aligned (a float64 of a CDR message sits 4 bytes past a multiple
of 8 in the buffer), which is why the signature is written with numba's types, not a string.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import kernel
from ..core.constants import NS_PER_S

try:
    from numba import types as _t
except ImportError:                        # pragma: no cover - numba is a dependency
    SIGNATURE = None
else:
    def _loose(dtype: object, ndim: int) -> object:
        return _t.Array(dtype, ndim, 'A', aligned=False)

    _VIEWS = (_loose(_t.int32, 1), _loose(_t.uint32, 1), _loose(_t.float64, 2))
    SIGNATURE = _t.void(*_VIEWS, *_VIEWS, _t.Array(_t.int64, 1, 'C'), _loose(_t.float64, 2),
                        _loose(_t.float64, 1), _t.float64, _t.boolean, _loose(_t.float64, 1),
                        _t.boolean)


@kernel(SIGNATURE)
def write_poses(sec0: np.ndarray, nanosec0: np.ndarray, pose0: np.ndarray, sec: np.ndarray,
                nanosec: np.ndarray, pose: np.ndarray, times_ns: np.ndarray, xy: np.ndarray,
                z_column: np.ndarray, z: float, use_z_column: bool, yaw: np.ndarray,
                use_yaw: bool) -> None:
    """The N poses of ``times_ns`` (N,) [ns] and ``xy`` (N, >=2) into a Path's views.

    The first pose into ``sec0``, ``nanosec0``, ``pose0`` (1, ...), the others into ``sec``,
    ``nanosec``, ``pose`` (N-1 or more, ...): the stamp's floor division by 1e9 and its
    remainder; x, y, z (``z_column[i]`` or the scalar ``z``), then the quaternion of ``yaw[i]``
    about z (x and y zero). Without ``use_yaw`` the first pose gets the identity and the others'
    orientations are left as they are.
    """
    for i in range(times_ns.shape[0]):
        t = times_ns[i]
        if i == 0:
            s, n, p, k = sec0, nanosec0, pose0, 0
        else:
            s, n, p, k = sec, nanosec, pose, i - 1
        s[k] = t // NS_PER_S
        n[k] = t % NS_PER_S
        p[k, 0] = xy[i, 0]
        p[k, 1] = xy[i, 1]
        p[k, 2] = z_column[i] if use_z_column else z
        if use_yaw:
            half = 0.5 * yaw[i]
            p[k, 5] = math.sin(half)
            p[k, 6] = math.cos(half)
        elif i == 0:
            p[k, 3] = p[k, 4] = p[k, 5] = 0.0
            p[k, 6] = 1.0
