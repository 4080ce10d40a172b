# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""A MuJoCo humanoid on the planner's references (needs the ``humanoid`` extra).

``model`` loads the package's 12-DoF biped; the other modules are the parts of its closed
loop without ROS. Importing this package imports MuJoCo, so the top-level ``bipedplan_ros``
does not import it.
"""
