# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The paper's mathematics: the LIP, ZMP bases with exact integrals, the design C alpha = b.

Swing compensation and footstep geometry. numpy and scipy only (no rclpy, no numba).
"""
