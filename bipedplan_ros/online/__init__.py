# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The online planner: the walk, goals and footstep requests, the horizon's QP, standing balance.

Timing adaptation, and the plan it returns (:class:`Planner`, :class:`Plan`).
"""
