"""Errors of the simulator that are not about bad input values (those use ``ogamus.core`` errors)."""

from __future__ import annotations

from ogamus.core.errors import OgamusError


class EnvStateError(OgamusError, RuntimeError):
    """The environment was used out of order: ``step`` before ``reset``, after ``Stop`` or after ``close``."""
