# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""Exceptions of bipedplan, all derived from :class:`BipedplanError`.

Every error the library raises on purpose derives from it, so callers (the node, the command line)
can catch them alone.
"""

from __future__ import annotations

from typing import Any


class BipedplanError(Exception):
    """Base class of the project's own errors."""


class InvalidInput(BipedplanError, ValueError):
    """A value given to the library is out of its domain (the message names it)."""


class ParameterError(InvalidInput):
    """A planner parameter is invalid; nothing was changed."""


class ScenarioError(InvalidInput):
    """A scenario file does not follow the documented schema."""


class DesignError(BipedplanError):
    """The constraints C alpha = b have no exact solution.

    Attributes:
        residual: Norm of ``C alpha - b`` for the least-squares ``alpha`` [m].
        alpha: The least-squares (or best bounded) solution.
        details: Free-form context (matrix rank, which constraints, ...).
    """

    def __init__(self, message: str, residual: float, alpha: Any = None,
                 details: dict | None = None) -> None:
        super().__init__(message)
        self.residual = residual
        self.alpha = alpha
        self.details = details or {}
