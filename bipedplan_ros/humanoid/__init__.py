# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""A MuJoCo humanoid on the planner's references (needs the ``humanoid`` extra).

The modules, from the model up:

- ``model``: the package's 12-DoF biped (``models/biped.xml``) and its indices;
- ``feet``: sole references from a plan (the swing of eq. (24), smoothly retargeted);
- ``path_references``: the same references from sampled paths (the planner's topics);
- ``wrench``: the LIP ground reaction shared between the soles, and its joint torques;
- ``controller``: the whole-body controller (mink IK and feed-forward), one ``step`` per
  control period;
- ``measure``: CoM state, centre of pressure, falls;
- ``robot``: physics, controller and measurement, one control period at a time;
- ``sim``: the closed loop with the planner, without ROS;
- ``video``: offscreen frames as GIF or MP4; ``bench``: the push frontier and the humanoid
  section of ``bipedplan bench``.

Importing this package imports nothing; its modules import MuJoCo (and mink), which the
top-level ``bipedplan_ros`` never does (``bringup`` reads the constant below).
"""

#: [m/s^2] What the humanoid's swing foot can add to follow a moving foothold.
#: Without a bound the planner moves the next foothold 10-15 cm in the last 50 ms of a
#: swing after a late push; the foot cannot follow, lands short, and the planner keeps the
#: foothold it planned (it is not told where the foot landed), so its ZMP lies off the
#: real sole (backward push at phase 0.9: 0.525 m/s). With the bound the foothold stays
#: where the swing can take it and the next steps and the timing absorb the rest; 20-50
#: recover the same frontier cells, 30 is in the middle (test/bench/RESULTS.md).
SWING_FOOT_ACCELERATION = 30.0
