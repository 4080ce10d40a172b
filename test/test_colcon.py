# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The package builds in a colcon workspace and `ros2 run bipedplan planner_node` would work.

``ros2 run PKG EXE`` runs ``get_package_prefix(PKG)/lib/PKG/EXE``; the test builds a copy
of the sources with the venv's colcon, checks what is installed, then starts that
executable with the workspace's environment and talks to it over DDS.
"""

from __future__ import annotations

import os
from pathlib import Path as FilePath
import shutil
import subprocess
import sys

from node_helpers import NodeProcess, Probe, REPO
import pytest

COLCON = FilePath(sys.executable).parent / 'colcon'
SOURCES = ('setup.py', 'setup.cfg', 'package.xml', 'LICENSE', 'resource', 'config',
           'bipedplan_ros')


def _workspace_environment(install: FilePath) -> dict[str, str]:
    """The environment `source install/setup.bash` gives, on top of this one."""
    command = ['bash', '-c', f'source {install}/setup.bash >/dev/null && env -0']
    out = subprocess.run(command, capture_output=True, check=True, timeout=60).stdout
    env = dict(item.split('=', 1) for item in out.decode().split('\0') if '=' in item)
    return env


@pytest.fixture(scope='module')
def workspace(tmp_path_factory) -> FilePath:
    """A colcon workspace with a copy of the package built in it."""
    if not COLCON.exists():
        pytest.skip(f'{COLCON} not installed')
    root = tmp_path_factory.mktemp('ws')
    package = root / 'src' / 'bipedplan'
    package.mkdir(parents=True)
    for name in SOURCES:
        source = REPO / name
        if source.is_dir():
            shutil.copytree(source, package / name,
                            ignore=shutil.ignore_patterns('__pycache__', '*.pyc'))
        else:
            shutil.copy2(source, package / name)
    env = dict(os.environ)
    env.pop('AMENT_PREFIX_PATH', None)
    build = subprocess.run([str(COLCON), 'build', '--event-handlers', 'console_direct-'],
                           cwd=root, env=env, capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, build.stdout + build.stderr
    return root


def test_colcon_build_installs_the_executables_index_marker_and_share_files(workspace) -> None:
    """colcon build installs the executables, the index marker and the share files.

    lib/bipedplan/planner_node (what `ros2 run` resolves) and the other executables, the ament
    index marker, package.xml, config/planner.yaml and the viewer files.
    """
    install = workspace / 'install' / 'bipedplan'
    for exe in ('planner_node', 'sim_node', 'recorder', 'bringup'):
        path = install / 'lib' / 'bipedplan' / exe
        assert path.is_file() and os.access(path, os.X_OK), exe
    assert (install / 'share' / 'ament_index' / 'resource_index' / 'packages'
            / 'bipedplan').is_file()
    assert (install / 'share' / 'bipedplan' / 'package.xml').is_file()
    assert (install / 'share' / 'bipedplan' / 'config' / 'planner.yaml').is_file()
    for viewer in ('bipedplan.rviz', 'bipedplan_foxglove.json'):
        assert (install / 'share' / 'bipedplan' / 'config' / viewer).is_file(), viewer


def test_installed_planner_node_starts_with_the_installed_config_and_answers(workspace,
                                                                             tmp_path) -> None:
    """The installed planner_node, run with the workspace environment.

    Finds its config through the ament index, loads it with --params-file and answers the replan
    service.
    """
    env = _workspace_environment(workspace / 'install')
    lookup = subprocess.run(
        [sys.executable, '-c', 'import bipedplan_ros, bipedplan_ros.tools.bringup as b; '
         'print(bipedplan_ros.__file__); print(b.package_config())'],
        env=env, cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert lookup.returncode == 0, lookup.stderr
    module_file, config = lookup.stdout.split()
    assert str(workspace / 'install') in module_file
    assert config == str(workspace / 'install' / 'bipedplan' / 'share' / 'bipedplan' / 'config'
                         / 'planner.yaml')
    exe = workspace / 'install' / 'bipedplan' / 'lib' / 'bipedplan' / 'planner_node'
    node = NodeProcess([str(exe), '--ros-args', '--params-file', config, '-r',
                        '__ns:=/colcon_test'], tmp_path / 'planner.log', env=env, cwd=tmp_path)
    probe = Probe('colcon_probe', namespace='/colcon_test')
    try:
        response = probe.trigger('replan', timeout=30.0)
        assert not response.success
        assert 'no com_state' in response.message
    finally:
        probe.close()
        code = node.stop()
    assert code == 0, node.output()
