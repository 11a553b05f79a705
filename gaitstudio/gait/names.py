"""The names a gait file may give: of the gait and of its legs."""

from __future__ import annotations

import re

NAME_PATTERN = re.compile(r"^[A-Za-z0-9_-]{1,64}$")
"""Gait names: letters, digits, '_' and '-' (1 to 64 characters)."""
LEG_NAME_PATTERN = re.compile(r"^[A-Za-z0-9_.-]{1,32}$")
"""Leg names: letters, digits, '_', '.' and '-' (1 to 32 characters)."""

__all__ = ["LEG_NAME_PATTERN", "NAME_PATTERN"]
