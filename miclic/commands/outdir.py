"""Output directories, checked before anything runs: a command that would fail to write its
results says so in one line first, instead of a traceback after the simulation.

A run directory keeps a list of the files the command wrote (`.miclic-files.json`); the next
run into it removes exactly those and nothing else, so no stale figure of another scenario stays
mixed in, and a directory holding files that miclic did not write is refused.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from miclic.errors import ScenarioError

FILE_LIST = ".miclic-files.json"


def check_writable(path: str | Path, flag: str = "--out") -> Path:
    """`path` as a directory this process can create or write into; ScenarioError otherwise.

    Nothing is created: the nearest existing ancestor is probed with a temporary file."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ScenarioError(f"{flag} = '{path}' is invalid: it is an existing file; must be a directory "
                            "(a new one, or one this command wrote before)")
    anc = path
    while not anc.exists():
        anc = anc.parent
    if not anc.is_dir():
        raise ScenarioError(f"{flag} = '{path}' is invalid: '{anc}' is a file, so no directory can be made under it")
    try:
        fd, probe = tempfile.mkstemp(prefix=".miclic-probe-", dir=anc)
    except OSError as exc:
        raise ScenarioError(f"{flag} = '{path}' is invalid: '{anc}' is not writable ({exc.strerror})") from None
    os.close(fd)
    os.unlink(probe)
    return path


def previous_files(out: Path, command: str) -> list[Path]:
    """The files an earlier `command` wrote into `out` (to be replaced); ScenarioError if `out`
    holds anything else, so no one's files are overwritten or left mixed with new ones."""
    out = Path(out)
    if not out.is_dir():
        return []
    listed: list[Path] = []
    record = out / FILE_LIST
    if record.is_file():
        try:
            data = json.loads(record.read_text(encoding="utf-8"))
            if data.get("command") == command:
                listed = [out / name for name in data.get("files", []) if "/" not in name and name != FILE_LIST]
        except (json.JSONDecodeError, AttributeError):
            listed = []
    known = {p.name for p in listed} | {FILE_LIST}
    others = sorted(p.name for p in out.iterdir() if p.name not in known)
    if others:
        shown = ", ".join(others[:4]) + (f" and {len(others) - 4} more" if len(others) > 4 else "")
        raise ScenarioError(f"--out = '{out}' is invalid: it holds files that miclic {command} did not write ({shown}); "
                            "choose a new or empty directory")
    return listed


def replace_files(out: Path, command: str, old: list[Path]) -> None:
    """Remove the earlier run's files (the list from previous_files) before writing new ones."""
    for p in old:
        if p.is_file():
            p.unlink()
    (Path(out) / FILE_LIST).unlink(missing_ok=True)


def record_files(out: Path, command: str, files: list[Path]) -> None:
    """Write the list of what this run wrote into `out`."""
    names = sorted({Path(f).name for f in files})
    (Path(out) / FILE_LIST).write_text(json.dumps({"command": command, "files": names}, indent=1) + "\n",
                                       encoding="utf-8")
