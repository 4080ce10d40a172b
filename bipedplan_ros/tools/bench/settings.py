# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The benchmark's one scenario: the model, the walks and the loop rates every measure uses.

Same model everywhere (LIP, z_c = 0.8 m, the package's gravity, step 0.5 s), same
footholds, same horizon; :func:`planner_params` gives bipedplan these settings.
"""

from __future__ import annotations

import math
import sys
import time
from typing import Any

from ...core.constants import GRAVITY

STEP_DURATION = 0.5     # [s]
COM_HEIGHT = 0.8        # [m]
STEP_LENGTH = 0.2       # [m] nominal forward step of the walks
STEP_WIDTH = 0.2        # [m]
MAX_STEP = 0.4          # [m] bipedplan's max_step_length (the push comparison's l_max)
MIN_STEP_DURATION = 0.3  # [s]
HORIZON_STEPS = 6
EVAL_SAMPLES = 100      # samples of the evaluated plan
EVAL_HORIZON = 2.0      # [s]
CONTROL_DT = 0.005      # [s] replanning period of the closed loops
MPC_PERIOD = 0.1        # [s]
MPC_STEPS = 16          # 1.6 s
PREVIEW = 1.6           # [s]
PUSH_PHASES = (0.1, 0.5, 0.9)   # elapsed share of the single support at the push
REST_SPEED = 0.05       # [m/s] "at rest" at the end of a push trial
FREEZE = 0.05           # [s] foothold_freeze_time of the push rows with a frozen foothold
OMEGA = math.sqrt(GRAVITY / COM_HEIGHT)  # [1/s]


def log(message: str) -> None:
    """Progress on stderr (stdout carries only the table)."""
    print(f'[bench {time.strftime("%H:%M:%S")}] {message}', file=sys.stderr, flush=True)


def planner_params(**changes: Any) -> Any:
    """bipedplan's :class:`PlannerParams` for the benchmark's walks, with ``changes``."""
    from ...online.params import PlannerParams

    base = {'step_duration': STEP_DURATION, 'com_height': COM_HEIGHT, 'gravity': GRAVITY,
            'max_step_length': MAX_STEP, 'min_step_duration': MIN_STEP_DURATION,
            'horizon_steps': HORIZON_STEPS, 'nominal_step_length': STEP_LENGTH,
            'nominal_step_width': STEP_WIDTH}
    base.update(changes)
    return PlannerParams(**base)
