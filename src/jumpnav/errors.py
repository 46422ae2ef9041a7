"""The jumpnav exception tree.

Every error the library raises on bad input or a failed computation derives from
:class:`JumpnavError`, so a caller (and the CLI, which maps it to exit code 2) can
catch them all at once.
"""

from __future__ import annotations


class JumpnavError(Exception):
    """Base class of every jumpnav error."""


class ParameterError(JumpnavError, ValueError):
    """A parameter (file or argument) is missing, unknown or out of range."""


class ModelError(JumpnavError):
    """A robot or scene model could not be built or is inconsistent."""


class SolveError(JumpnavError):
    """An optimization did not converge; carries the solver status and details."""

    def __init__(self, message: str, status: str = "", details: dict | None = None):
        super().__init__(message)
        self.status = status
        self.details = details or {}
