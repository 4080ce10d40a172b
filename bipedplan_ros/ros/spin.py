# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Run one node in its own process until SIGINT or SIGTERM, with the EventsExecutor.

rclpy's own signal handlers turn SIGINT into a ``KeyboardInterrupt`` raised inside
whatever callback is running (logged as a FATAL exception), and ``EventsExecutor.spin()``
does not return when they shut the context down. Here the signals only set a flag; the
loop spins with a timeout, sees the flag within ``SPIN_TIMEOUT`` and shuts down cleanly.
"""

from __future__ import annotations

import gc
import signal
import sys
from typing import Any, Callable

SPIN_TIMEOUT = 0.1  # [s]


def run_node(name: str, factory: Callable[[], Any], argv: list[str] | None) -> int:
    """``rclpy.init`` with ``argv``, build the node, spin it until a signal; exit status.

    Args:
        name: Program name (for messages and ``argv[0]``).
        factory: Builds the node (after ``rclpy.init``); an exception there is reported
            as a start-up failure with exit status 1.
        argv: Command-line arguments after the program name (``sys.argv[1:]`` if None).
    """
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions

    stop: list[int] = []

    def on_signal(signum: int, _frame: Any) -> None:
        stop.append(signum)

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    args = [name, *(sys.argv[1:] if argv is None else argv)]
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = factory()
    except Exception as error:  # noqa: BLE001 - e.g. bad parameters: say why, exit 1
        print(f'{name}: cannot start: {error}', file=sys.stderr)
        rclpy.try_shutdown()
        return 1
    executor = EventsExecutor(context=node.context)
    executor.add_node(node)
    # What start-up made (rclpy, numpy, numba, the messages) lives as long as the process:
    # frozen out of the garbage collector's sight, it is not walked by a full collection,
    # which would otherwise stall whatever state callback it interrupts for many replans.
    gc.freeze()
    try:
        while not stop and node.context.ok():
            executor.spin_once(timeout_sec=SPIN_TIMEOUT)
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


class ThrottledWarnings:
    """``logger.warning`` at most once per ``period`` per key, checked before calling rclpy.

    rclpy's own ``throttle_duration_sec`` inspects the caller's frame and source file on
    every call, logged or not: a cost that a flood of bad input at 500 Hz would pay on
    every message.
    """

    def __init__(self, logger: Any, period: float = 1.0) -> None:
        self._logger = logger
        self._period = period
        self._last: dict[str, float] = {}

    def __call__(self, key: str, text: str) -> None:
        """Log ``text`` unless a warning of ``key`` was logged less than a period ago."""
        import time

        now = time.monotonic()
        last = self._last.get(key)
        if last is None or now - last >= self._period:
            self._last[key] = now
            self._logger.warning(text)
