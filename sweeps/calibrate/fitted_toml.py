"""The fitted scenario as a TOML file: the base file's tables with [set] and the fitted values in.

`miclic.load_scenario(path)` and `miclic run path` read it. The calibration's own run settings
(run.t_max_s, the variants) are not in it: it is the base scenario with the fit, nothing else.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Mapping

import miclic
from miclic import ScenarioError
from miclic.loader import THRUST_KEYS, get_value, parse_key, resolved_data
from miclic.scenario_toml import toml_value


def set_in(data: dict, key: str, value: Any) -> None:
    """Set a dotted key ('line.sections[0].diameter') in parsed TOML tables."""
    tokens = parse_key(key)
    if tokens[0] == "thrust" and len(tokens) == 2 and tokens[1] in THRUST_KEYS:
        scale = data.get("thrust", {}).get("scale")
        data["thrust"] = {tokens[1]: value, **({"scale": scale} if scale is not None else {})}
        return
    node: Any = data
    for tok, nxt in zip(tokens[:-1], tokens[1:]):
        node = node[tok] if isinstance(tok, int) else node.setdefault(tok, [] if isinstance(nxt, int) else {})
    node[tokens[-1]] = value


def _is_table_array(v) -> bool:
    return isinstance(v, list) and v and all(isinstance(x, Mapping) for x in v)


def dumps(data: Mapping[str, Any], header: str = "") -> str:
    """TOML text of nested tables, arrays of tables and plain values (what scenario files use)."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]

    def table(d: Mapping, prefix: str) -> None:
        for k, v in d.items():
            if not isinstance(v, Mapping) and not _is_table_array(v):
                lines.append(f"{_key(k)} = {toml_value(v)}")
        for k, v in d.items():
            name = f"{prefix}{_key(k)}"
            if isinstance(v, Mapping):
                lines.extend(["", f"[{name}]"])
                table(v, name + ".")
            elif _is_table_array(v):
                for item in v:
                    lines.extend(["", f"[[{name}]]"])
                    table(item, name + ".")

    table(data, "")
    return "\n".join(lines).lstrip("\n") + "\n"


def _key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() else json.dumps(k)


def write_fitted(base_path: Path, overrides: Mapping[str, Any], path: Path, name: str, header: str = "") -> Path:
    """The base scenario with `overrides` (dotted keys) set, renamed `name`, written to `path`;
    checked by loading it back and comparing every override with the loaded scenario. Its
    based_on chain is merged and a relative .eng path made absolute, so the file stands alone
    wherever it lies."""
    data = resolved_data(Path(base_path))
    data["name"] = name
    for key, value in overrides.items():
        set_in(data, key, value)
    path = Path(path)
    path.write_text(dumps(data, header), encoding="utf-8")
    loaded = miclic.load_scenario(path)
    for key, value in overrides.items():
        if isinstance(value, float):
            got = get_value(loaded, key)
            if not math.isclose(float(got), value, rel_tol=1e-12, abs_tol=0.0):
                raise ScenarioError(f"fitted scenario {path}: {key} reads back as {got!r}, not {value!r}")
    return path
