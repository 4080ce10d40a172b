# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The ROS 2 shell: the nodes, their process loop.

Also the message code (checks, CDR, paths, markers, diagnostics). The only layer that imports
rclpy.
"""
