"""The package layout stays honest: who may import whom (STYLE.md), checked on the source."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# package -> top-level modules it must never import
FORBIDDEN = {
    "miclic": {"exudyn", "dask", "distributed", "reference_exudyn", "reference_kane", "sweeps"},
    "tmm_taichi": {"exudyn", "dask", "distributed", "reference_exudyn", "reference_kane", "sweeps"},
    "reference_exudyn": {"tmm_taichi", "sweeps", "dask", "distributed", "taichi"},
    "reference_kane": {"tmm_taichi", "sweeps", "exudyn", "dask", "distributed", "taichi"},
}


def _imports(path: Path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module.split(".")[0]


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_package_imports_respect_the_layering(package):
    bad = []
    for path in sorted((ROOT / package).rglob("*.py")):
        if package == "miclic" and path.parent.name == "commands":
            continue  # the CLI's sub-commands are thin wrappers that load the solvers lazily
        for mod in _imports(path):
            if mod in FORBIDDEN[package]:
                bad.append(f"{path.relative_to(ROOT)} imports {mod}")
    assert not bad, "\n".join(bad)
