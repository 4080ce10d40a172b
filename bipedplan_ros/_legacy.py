# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The module paths of bipedplan 0.1 (flat modules), kept for one release.

``import bipedplan_ros.planner`` still works and gives the module that now lives at
``bipedplan_ros.online.planner`` (the same module object, with a DeprecationWarning); the
table below is the map from the old paths to the new ones. A module that was split maps
to a tuple of new modules: its old path gives a module made on the spot that holds the
public names of all of them (the first one's where a name occurs twice).
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
from types import ModuleType
import warnings

MOVED = {
    'basis': 'core.basis', 'lip': 'core.lip', 'design': 'core.design',
    'swing': 'core.swing', 'footsteps': 'core.footsteps',
    'params': 'online.params', 'plan': 'online.plan', 'planner': 'online.planner',
    'boxqp': 'online.boxqp', 'kernels': 'fast',
    'planner_node': 'ros.planner_node', 'sim_node': 'ros.sim_node',
    'recorder': 'ros.recorder', 'ros_spin': 'ros.spin',
    'conversions': ('ros.checks', 'ros.cdr', 'ros.paths', 'ros.markers', 'ros.diagnostics'),
    'cli': 'tools.cli', 'scenario': 'tools.scenario', 'figures': 'tools.figures',
    'plotting': 'tools.plotting', 'bringup': 'tools.bringup', 'bench_cli': 'tools.bench.cli',
    'baselines': 'tools.bench.baselines',
}
_PACKAGE = __name__.rpartition('.')[0]


class _MovedModules(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds ``bipedplan_ros.<old>`` (and below it) and loads the module it moved to."""

    @staticmethod
    def _target(fullname: str) -> str | tuple[str, ...] | None:
        prefix = _PACKAGE + '.'
        if not fullname.startswith(prefix):
            return None
        first, _, rest = fullname[len(prefix):].partition('.')
        new = MOVED.get(first)
        if new is None:
            return None
        if isinstance(new, tuple):      # a split module has no submodules
            return None if rest else tuple(prefix + part for part in new)
        return f'{prefix}{new}' + (f'.{rest}' if rest else '')

    def find_spec(self, fullname: str, path: object = None,
                  target: object = None) -> importlib.machinery.ModuleSpec | None:
        if self._target(fullname) is None:
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> None:
        return None                     # (a placeholder, replaced in exec_module)

    def exec_module(self, module: ModuleType) -> None:
        name = module.__name__
        new = self._target(name)
        where = ', '.join(new) if isinstance(new, tuple) else new
        warnings.warn(f'{name} moved to {where}; the old path goes in bipedplan 0.3',
                      DeprecationWarning, stacklevel=3)
        # The import system returns what sys.modules holds after exec_module: the real one.
        sys.modules[name] = (_merged(name, new) if isinstance(new, tuple)
                             else importlib.import_module(new))


def _merged(name: str, targets: tuple[str, ...]) -> ModuleType:
    """A module holding the public names (``__all__``) of the ``targets`` modules."""
    merged = ModuleType(name, f'{name} of bipedplan 0.1, now {", ".join(targets)}.')
    public: set[str] = set()
    for target in reversed(targets):                # the first target's names win
        module = importlib.import_module(target)
        names = getattr(module, '__all__', None) or [
            n for n in vars(module) if not n.startswith('_')]
        for attribute in names:
            setattr(merged, attribute, getattr(module, attribute))
        public.update(names)
    merged.__all__ = sorted(public)
    return merged


def install() -> None:
    """Register the finder once (at the end of ``sys.meta_path``: real modules first)."""
    if not any(isinstance(f, _MovedModules) for f in sys.meta_path):
        sys.meta_path.append(_MovedModules())
