"""The notebooks' size switch: ``SLAMNAV_PROFILE=quick`` (default) or ``full``.

Every notebook of the book asks this module, and only this module, how big to make its live
runs: ``quick`` finishes each notebook in well under a minute on two cores (the book build and
the tests use it); ``full`` runs the same cells at the thesis's sizes.

    >>> from slamnav import profile, sized
    >>> profile()                       # doctest: +SKIP
    'quick'
    >>> sized(quick=200, full=2000)     # doctest: +SKIP
    200
"""

from __future__ import annotations

import os

__all__ = ["PROFILES", "ENV_VAR", "profile", "sized"]

ENV_VAR = "SLAMNAV_PROFILE"
PROFILES = ("quick", "full")


def profile() -> str:
    """The active profile, read from ``$SLAMNAV_PROFILE`` (unset or empty means ``quick``).

    Raises ValueError naming the bad value for anything but ``quick`` or ``full``."""
    value = os.environ.get(ENV_VAR, "").strip().lower() or "quick"
    if value not in PROFILES:
        raise ValueError(f"{ENV_VAR} must be 'quick' or 'full', got {os.environ.get(ENV_VAR)!r}")
    return value


def sized(quick, full):
    """``quick`` under the quick profile, ``full`` under the full one."""
    return full if profile() == "full" else quick
