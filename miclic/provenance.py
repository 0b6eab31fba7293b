"""What made a result: package versions (from the installed metadata, nothing imported) and the
git commit of the source tree when it is a checkout. Recorded in every summary.json."""

from __future__ import annotations

import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path


def package_version(name: str) -> str | None:
    """The installed distribution's version, None if it is not installed."""
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def miclic_version() -> str:
    """The miclic version from the package metadata (the source tree's __version__ if not installed)."""
    v = package_version("miclic")
    if v is None:
        from . import __version__
        v = __version__
    return v


def git_commit(root: Path | None = None) -> dict[str, object] | None:
    """{'commit': sha, 'dirty': bool} of the checkout holding this source tree, None if it is not one."""
    root = Path(root or Path(__file__).resolve().parent.parent)
    try:
        sha = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True,
                             timeout=10)
        if sha.returncode != 0:
            return None
        status = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                                capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return {"commit": sha.stdout.strip(), "dirty": bool(status.stdout.strip()), "tree": str(root)}


def provenance() -> dict[str, object]:
    """Versions of miclic, Python, Taichi, Exudyn, NumPy, pandas; the git commit; the machine."""
    return {
        "miclic": miclic_version(),
        "git": git_commit(),
        "python": sys.version.split()[0],
        "taichi": package_version("taichi"),
        "exudyn": package_version("exudyn"),
        "numpy": package_version("numpy"),
        "pandas": package_version("pandas"),
        "machine": f"{platform.machine()} {platform.system()} {platform.release()}",
    }
