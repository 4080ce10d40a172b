# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The constants every layer shares, each defined once.

The foot is the planner's support model (the region the ZMP may use while standing and at
the end of a walk); markers and plots draw the same footprint, so what a user sees is what
the planner assumed.
"""

from __future__ import annotations

GRAVITY = 9.81            # [m/s^2] default gravity of the LIP
FOOT_LENGTH = 0.2         # [m] sole length (x in the foot frame)
FOOT_WIDTH = 0.1          # [m] sole width (y in the foot frame)
FOOT_THICKNESS = 0.02     # [m] drawn thickness of a footprint marker
MAX_POSITION = 1.0e4      # [m] larger CoM, goal or foothold coordinates are refused as absurd
MAX_SPEED = 50.0          # [m/s] larger CoM velocities (or pushes) are refused as absurd
MAX_GOAL_DISTANCE = 100.0  # [m] goals and footholds farther from the feet are unreachable
NS_PER_S = 1_000_000_000  # nanoseconds per second (ROS stamps)
