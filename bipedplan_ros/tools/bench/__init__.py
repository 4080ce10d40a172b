# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The benchmark behind ``bipedplan bench``.

Bipedplan beside its baselines (preview control, LIPM MPC, placo) on the same walks, in the same
run.

- :mod:`.cli`: the command (options, the run of every measure, the printed table);
- :mod:`.settings`: the one scenario (model, walks, rates); :mod:`.loop`: bipedplan in
  closed loop with an ideal LIP;
- a module per measure: :mod:`.timing` (1, CPU per replan), :mod:`.push` (2, largest
  push), :mod:`.tracking` (3, a 10-step walk), :mod:`.node_latency` (4, a program of its
  own, with :mod:`.references`), :mod:`.memory` (5, with its load :mod:`.state_publisher`);
- :mod:`.report` (the table and summary) and :mod:`.machine` (what was measured on what);
- :mod:`.baselines`: what a humanoid team would use instead.
"""
