"""Shared fixtures. Taichi is initialised once per test process, on the CPU (a GPU run of the same
kernel is a benchmark/device check, not part of the default suite: one process holds one arch)."""

import pytest

import miclic


@pytest.fixture(scope="session")
def tmm():
    import tmm_taichi

    tmm_taichi.init("cpu")
    return tmm_taichi


def chain(n: int, **over):
    """The validation chain with n rods and every angle in the history."""
    sets = {"line.sections[0].length": float(n), "outputs.phi_segments": list(range(1, n + 1))}
    sets.update(over)
    return miclic.load_scenario("validation_chain", sets)


def paper(case=1, **over):
    return miclic.load_scenario("paper_2019", {"thrust.case": case, **over})
