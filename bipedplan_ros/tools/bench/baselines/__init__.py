# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Baselines of ``bipedplan bench``: what a humanoid team would use instead.

- :mod:`.gait`: the shared scenario, fixed footholds and touchdown times on one LIP;
- :mod:`.preview`: Kajita's ZMP preview control (gains from the discrete Riccati equation);
- :mod:`.lipm_mpc`: a Wieber/Herdt LIPM MPC (jerk input, ZMP in the support) with ``qpmpc``;
- :mod:`.placo_wpg`: ``placo``'s walk pattern generator on a biped of boxes.

Benchmark-only: nothing here is imported by the package, and each module imports its
optional dependency (``qpmpc``, ``placo``) only when used.
"""
