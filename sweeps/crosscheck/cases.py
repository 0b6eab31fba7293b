"""The cross-check's cases: validation chains and full flights of the shipped scenarios."""

from __future__ import annotations

from dataclasses import dataclass

import miclic

@dataclass(frozen=True)
class Case:
    """A scenario and the references it is checked against ('kane', 'exudyn')."""

    name: str
    scenario: miclic.Scenario
    references: tuple[str, ...]
    description: str = ""

    @property
    def is_chain(self) -> bool:
        return self.scenario.kind == "pinned_chain"


def chain_case(n: int) -> Case:
    """Validation chain of N rods; phi_1 and phi_50 (phi_N if N < 50) are compared."""
    ks = [1, 50] if n >= 50 else [1, n]
    sc = miclic.load_scenario("validation_chain", {"outputs.phi_segments": [1], "line.sections[0].length": float(n)})
    sc = miclic.apply_overrides(sc, {"outputs.phi_segments": ks})
    return Case(f"chain_{n}", sc, ("kane", "exudyn"), f"validation chain, N = {n}, 2 s")


def flight_case(base: str, k: int, short: bool = False, overrides: dict | None = None) -> Case:
    """Thrust case k of the shipped scenario `base` (paper_2019 or baseline), a full flight to the
    impact; short=True uses a 20 m + 10 m line (30 segments) for fast tests of the table logic."""
    over = {"thrust.case": k, **(overrides or {})}
    prefix = "paper" if base == "paper_2019" else base
    desc = f"{base} case {k}"
    name = f"{prefix}_case{k}"
    if short:
        over.update({"outputs.phi_segments": [1, 30], "line.sections[0].length": 20.0, "line.sections[1].length": 10.0})
        desc += ", line shortened to 20 m + 10 m"
        name += "_short"
    return Case(name, miclic.load_scenario(base, over), ("exudyn",), desc)


def paper_case(k: int, short: bool = False) -> Case:
    """paper_2019 (beta = 0.25) thrust case k."""
    return flight_case("paper_2019", k, short)


def baseline_case(k: int, short: bool = False) -> Case:
    """baseline (beta = 0.5) thrust case k."""
    return flight_case("baseline", k, short)


def default_cases() -> list[Case]:
    """chain N = 10 and 100, paper_2019 cases 1-4 and baseline case 1, all flights to the impact."""
    return [chain_case(10), chain_case(100), *(paper_case(k) for k in (1, 2, 3, 4)), baseline_case(1)]


def quick_cases() -> list[Case]:
    """The default test run's: chain N = 10 and one full flight, baseline case 1 (150 segments,
    through full deployment and the arrest, to the impact)."""
    return [chain_case(10), baseline_case(1)]


def case_by_name(name: str) -> Case:
    """'chain_<N>', 'paper_case<k>', 'baseline_case<k>', optionally with '_short'."""
    try:
        if name.startswith("chain_"):
            return chain_case(int(name[6:]))
        for prefix, base in (("paper_case", "paper_2019"), ("baseline_case", "baseline")):
            if name.startswith(prefix):
                rest = name[len(prefix):]
                return flight_case(base, int(rest.removesuffix("_short")), short=rest.endswith("_short"))
    except (ValueError, miclic.ScenarioError):
        pass
    raise miclic.ScenarioError(f"case = {name!r} is invalid: must be chain_<N>, paper_case<1-4> or baseline_case<1-4>, "
                               "optionally with _short")


