# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Scenario files: the paper's design problem as YAML, validated, and solved.

- :mod:`.spec`: the file format (every key, with units) and the validated
  :class:`Scenario`;
- :mod:`.parse`: :func:`load_scenario` and :func:`parse_scenario`, which name a bad key by
  its path;
- :mod:`.plan`: :func:`plan_scenario` and the solved :class:`ScenarioPlan`.

``config/scenarios/README.md`` has the format with examples.
"""

from .parse import load_scenario, parse_scenario
from .plan import plan_scenario, ScenarioPlan, swing_report
from .spec import Scenario, StepSpec, SwingSpec

__all__ = ['Scenario', 'ScenarioPlan', 'StepSpec', 'SwingSpec', 'load_scenario',
           'parse_scenario', 'plan_scenario', 'swing_report']
