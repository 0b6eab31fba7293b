"""Checks shared by the study files' readers (sweeps, calibrations): each failed check is one
ScenarioError line naming the field, the value and what is allowed."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping

from miclic import ScenarioError


def source_dir(source_path: str | Path) -> Path:
    """The folder a study file's relative paths (base scenario, .eng files) are resolved against:
    the file's own, or the working directory for a study built in memory (no path)."""
    return Path(source_path).parent if source_path else Path.cwd()


def is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def is_num(v) -> bool:
    """A finite int or float (not a bool)."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def expect(condition: bool, field_: str, value, allowed: str) -> None:
    if not condition:
        shown = "(missing)" if value is None else repr(value)
        raise ScenarioError(f"{field_} = {shown} is invalid: must be {allowed}")


def reject_unknown(spec: Mapping, allowed, where: str) -> None:
    for key in spec:
        if key not in allowed:
            name = f"{where}.{key}" if where else key
            raise ScenarioError(f"{name} = {spec[key]!r} is invalid: unknown key; allowed keys are {', '.join(allowed)}")
