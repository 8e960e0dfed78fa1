"""Switches read from the environment, in one place."""

from __future__ import annotations

import os


def native_disabled() -> bool:
    """True when ``ANIMKIT_NO_NATIVE`` is set to anything but empty or ``0``: every compiled path then takes its
    NumPy / Python reference (each module reads it once, at import, so hot paths do not look it up)."""
    return os.environ.get("ANIMKIT_NO_NATIVE", "").strip() not in ("", "0")
