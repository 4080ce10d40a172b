# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The numerical core imports without ROS and without numba, and never the layers above it."""

import ast
from pathlib import Path
import subprocess
import sys

PACKAGE = Path(__file__).resolve().parents[1] / 'bipedplan_ros'
CORE_FILES = sorted((PACKAGE / 'core').glob('*.py'))
CORE_MODULES = tuple('bipedplan_ros.core' + ('' if f.stem == '__init__' else f'.{f.stem}')
                     for f in CORE_FILES)
# Importable without ROS: the package (its __init__ imports the planner) and the tools the
# command line uses.
ROS_FREE = ('bipedplan_ros', *CORE_MODULES, 'bipedplan_ros.tools.scenario',
            'bipedplan_ros.tools.figures', 'bipedplan_ros.tools.cli')
ROS_TOPS = ('rclpy', 'nav_msgs', 'geometry_msgs', 'std_msgs', 'visualization_msgs',
            'diagnostic_msgs', 'std_srvs', 'rcl_interfaces', 'builtin_interfaces',
            'rosidl_runtime_py')
THIRD_PARTY = ('numpy', 'scipy')       # all the core may use besides the standard library
OWN = ('bipedplan_ros.core', 'bipedplan_ros.exceptions')


def imported_names(path: Path) -> list[str]:
    """Absolute names of every module ``path`` imports.

    Relative ones resolved, also the imports inside functions.
    """
    package = 'bipedplan_ros.core'
    names = []
    for node in ast.walk(ast.parse(path.read_text(encoding='utf-8'))):
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package.rsplit('.', node.level - 1)[0] if node.level else ''
            if node.module is None:         # from . import a, b: the modules a and b
                names += [f'{base}.{alias.name}' for alias in node.names]
            else:
                names.append(f'{base}.{node.module}' if base else node.module)
    return names


def allowed(name: str) -> bool:
    """Whether a core module may import ``name``."""
    top = name.split('.')[0]
    return (top in sys.stdlib_module_names or top in THIRD_PARTY
            or any(name == own or name.startswith(own + '.') for own in OWN))


def test_core_sources_import_only_numpy_scipy_and_the_core() -> None:
    """No core module (at top level or inside a function) imports numba, ROS.

    Messages or the fast/online/ros/tools layers: only the standard library, numpy, scipy, the
    core.
    """
    assert len(CORE_FILES) >= 10
    bad = {f.name: [n for n in imported_names(f) if not allowed(n)] for f in CORE_FILES}
    assert {k: v for k, v in bad.items() if v} == {}


def test_the_scan_sees_what_a_bad_import_looks_like(tmp_path) -> None:
    """The scan flags numba, rclpy and relative imports of the layers above the core."""
    sample = tmp_path / 'sample.py'
    sample.write_text('import numba\nfrom ..online import planner\nfrom .. import ros\n'
                      'from . import qp\n\n\ndef f():\n    from rclpy.node import Node\n',
                      encoding='utf-8')
    names = imported_names(sample)
    assert sorted(n for n in names if not allowed(n)) == [
        'bipedplan_ros.online', 'bipedplan_ros.ros', 'numba', 'rclpy.node']


def _fresh_modules(code: str) -> list[str]:
    """Run ``code`` in a fresh interpreter; the list it prints."""
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    return ast.literal_eval(proc.stdout.strip())


def test_core_modules_load_neither_numba_nor_rclpy_nor_the_upper_layers() -> None:
    """Imported on its own, the core loads no numba, no ROS and no upper layer.

    Imported as the package's namespace without its __init__ (which imports the planner), the core
    loads no numba, no ROS module and no module of the layers above.
    """
    code = ('import importlib, sys, types\n'
            "pkg = types.ModuleType('bipedplan_ros')\n"
            f'pkg.__path__ = [{str(PACKAGE)!r}]\n'
            "sys.modules['bipedplan_ros'] = pkg\n"
            f'for name in {CORE_MODULES!r}: importlib.import_module(name)\n'
            f"bad = {('numba', 'llvmlite') + ROS_TOPS!r}\n"
            "layers = ('fast', 'online', 'ros', 'tools')\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] in bad\n"
            "             or (m.startswith('bipedplan_ros.') and m.split('.')[1] in layers)))\n")
    assert _fresh_modules(code) == []


def test_core_modules_do_not_import_rclpy_or_messages() -> None:
    """The package and its core modules import in a fresh interpreter without rclpy or msgs."""
    code = ('import importlib, sys\n'
            f'for name in {ROS_FREE!r}: importlib.import_module(name)\n'
            f"print(sorted(m for m in sys.modules if m.split('.')[0] in {ROS_TOPS!r}))\n")
    assert _fresh_modules(code) == []
