# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The numerical core imports without ROS."""

import subprocess
import sys

CORE = ('bipedplan_ros', 'bipedplan_ros.core.basis', 'bipedplan_ros.core.lip', 'bipedplan_ros.core.design',
        'bipedplan_ros.core.swing', 'bipedplan_ros.tools.scenario', 'bipedplan_ros.tools.figures',
        'bipedplan_ros.tools.cli')


def test_core_modules_do_not_import_rclpy_or_messages():
    """The package and its core modules import in a fresh interpreter without rclpy or msgs."""
    code = ('import importlib, sys\n'
            f'for name in {CORE!r}: importlib.import_module(name)\n'
            "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'nav_msgs', "
            "'geometry_msgs', 'std_msgs', 'visualization_msgs', 'diagnostic_msgs', "
            "'std_srvs', 'rcl_interfaces', 'builtin_interfaces'))\n"
            'print(bad)\n')
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == '[]'
