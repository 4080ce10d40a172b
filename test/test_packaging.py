# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Packaging: every dependency the code imports is declared in package.xml with its rosdep key.

The package has its addresses, and CHANGELOG.rst is what catkin tools read.
"""

from __future__ import annotations

import ast
import re
import sys
import xml.etree.ElementTree as ElementTree

from node_helpers import REPO

PACKAGE = REPO / 'bipedplan_ros'
#: The rosdep key of each Python distribution the package imports (rosdistro's
#: rosdep/python.yaml; mcap comes with mcap-ros2-support).
ROSDEP_KEYS = {'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'numba': 'python3-numba',
               'yaml': 'python3-yaml', 'matplotlib': 'python3-matplotlib',
               'rosbags': 'python3-rosbags-pip', 'mcap': 'mcap-ros2-support',
               'mcap_ros2': 'mcap-ros2-support', 'mujoco': 'python3-mujoco-pip',
               'PIL': 'python3-pil', 'imageio': 'python3-imageio'}
#: Imported but without a rosdep key (pip only, the humanoid extra).
WITHOUT_KEY = {'mink', 'daqp'}
#: The benchmark's baselines and tools: the [bench] extra, not dependencies.
BENCH_ONLY = {'placo', 'qpmpc', 'qpsolvers', 'proxsuite', 'quadprog', 'threadpoolctl'}
#: ROS packages are imported under their own names.
ROS = re.compile(r'^(rclpy|ament_index_python|[a-z_]+_msgs|[a-z_]+_interfaces|std_srvs)$')


def _imports() -> set[str]:
    """The top-level names every module of the package imports (at any depth)."""
    names: set[str] = set()
    for path in PACKAGE.rglob('*.py'):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names.update(alias.name.split('.')[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split('.')[0])
    return names - set(sys.stdlib_module_names) - {'bipedplan_ros', '__future__'}


def _package_xml() -> ElementTree.Element:
    """The root of package.xml."""
    return ElementTree.parse(REPO / 'package.xml').getroot()


def test_every_import_is_declared_in_package_xml_with_its_rosdep_key() -> None:
    """Each ROS package the code imports is an exec_depend.

    Each Python distribution an exec_depend under its rosdep key (those without a key and the
    benchmark's aside).
    """
    root = _package_xml()
    declared = {e.text for e in root if e.tag in ('depend', 'exec_depend')}
    imports = _imports()
    ros = {name for name in imports if ROS.match(name)}
    assert ros - declared == set()
    python = imports - ros - WITHOUT_KEY - BENCH_ONLY
    assert python <= set(ROSDEP_KEYS), python - set(ROSDEP_KEYS)
    assert {ROSDEP_KEYS[name] for name in python} - declared == set()
    tests = {e.text for e in root if e.tag == 'test_depend'}
    assert {'ament_flake8', 'ament_pep257', 'python3-pytest'} <= tests


def test_package_xml_has_urls_and_the_version_of_setup_py() -> None:
    """package.xml names its website, repository and bug tracker, with setup.py's version."""
    root = _package_xml()
    types = {e.get('type') for e in root.iter('url')}
    assert types == {'website', 'repository', 'bugtracker'}
    version = re.search(r"version='([^']+)'", (REPO / 'setup.py').read_text()).group(1)
    assert root.findtext('version') == version


def test_changelog_reads_as_catkin_tools_write_it() -> None:
    """CHANGELOG.rst parses with catkin_pkg's changelog reader, and the README points to it.

    It has every version up to package.xml's.
    """
    from catkin_pkg.changelog import get_changelog_from_path

    text = (REPO / 'CHANGELOG.rst').read_text()
    changelog = get_changelog_from_path(str(REPO / 'CHANGELOG.rst'), 'bipedplan')
    versions = [version for version, _, _ in changelog.foreach_version(reverse=False)]
    assert versions[:4] == ['0.1.0', '0.1.1', '0.1.2', '0.1.3']
    assert versions[-1] == _package_xml().findtext('version')   # newest first in the file
    assert text.startswith('^' * 31 + '\nChangelog for package bipedplan\n')
    readme = (REPO / 'README.md').read_text()
    assert 'CHANGELOG.rst' in readme and '## Changelog of contract changes' not in readme
