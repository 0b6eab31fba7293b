"""An output of a finished Sobol study grouped by one input: its mean, spread and range over equal
shares of the input's draws, the numbers behind "what it means for a designer" in
docs/SENSITIVITY.md.

    python -m sweeps.sensitivity.by_input results/sensitivity laydown_offset_max_abs_m launch.azimuth_deg [--bins 4] [--above 1.75]

Only the rows of the design's matrices A and B are used: in Saltelli's layout each base point
has D + 2 runs (2 D + 2 with second order), A first and B last (`sweeps.design.saltelli_block`),
and these two are independent draws of the whole input distribution (2 N of them); the runs
between them change one input at a time and would weight the draws unevenly. Groups are
quantile bins of the input over those draws (4 bins: its quartiles), so each holds about the
same number of flights.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import pandas as pd

from miclic import ScenarioError

from ..definition import SweepDefinition
from ..design import saltelli_block
from ..storage import results_with_definition

COLUMNS = ("input_low", "input_high", "runs", "mean", "std", "min", "max")


def draws(table: pd.DataFrame, defn: SweepDefinition) -> pd.DataFrame:
    """The rows of A and B of a Sobol study (2 N runs)."""
    if defn.design != "sobol":
        raise ScenarioError(f"design.kind = {defn.design!r} is invalid for by_input: must be 'sobol' "
                            "(its A and B rows are the independent draws)")
    block = saltelli_block(defn)
    local = table["sim_id"].to_numpy() % block
    return table[(local == 0) | (local == block - 1)]


def binned(table: pd.DataFrame, defn: SweepDefinition, output: str, key: str, bins: int = 4,
           above: float | None = None) -> pd.DataFrame:
    """`output` over `bins` quantile bins of input `key` on the study's A and B draws: the bin's
    input range (the input's unit), its runs, and the output's mean, std, min and max (the
    output's unit; NaNs, e.g. a lay-down of a line that never fully deployed, left out). With
    `above` (the output's unit), also `share_above`: the share of the bin's runs whose output
    is larger (e.g. a lane offset over the lane limit)."""
    for name, value, allowed in (("output", output, table.columns), ("input", key, [a.key for a in defn.axes])):
        if value not in allowed:
            raise ScenarioError(f"{name} = {value!r} is invalid: must be one of {', '.join(map(str, allowed))}")
    if not (isinstance(bins, int) and 1 <= bins <= 100):
        raise ScenarioError(f"bins = {bins!r} is invalid: must be an integer between 1 and 100")
    d = draws(table, defn)
    x = pd.to_numeric(d[key], errors="coerce")
    y = pd.to_numeric(d[output], errors="coerce")
    groups = pd.qcut(x, bins, duplicates="drop")
    rows = []
    for interval, yb in y.groupby(groups, observed=True):
        xb = x[groups == interval]
        rows.append((xb.min(), xb.max(), len(yb), yb.mean(), yb.std(), yb.min(), yb.max())
                    + (() if above is None else (float((yb > above).mean()),)))
    return pd.DataFrame(rows, columns=list(COLUMNS) + ([] if above is None else ["share_above"]))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sweeps.sensitivity.by_input", description=__doc__.split("\n\n")[0])
    parser.add_argument("results", help="a finished Sobol sweep's directory or its results.parquet")
    parser.add_argument("output", help="a column of the results table, e.g. laydown_offset_max_abs_m")
    parser.add_argument("input", help="one of the study's axes, e.g. launch.azimuth_deg")
    parser.add_argument("--bins", type=int, default=4, help="quantile bins of the input (default 4: quartiles)")
    parser.add_argument("--above", type=float, help="also the share of runs whose output exceeds this value")
    args = parser.parse_args(argv)
    try:
        table, defn = results_with_definition(args.results, None, "by_input")
        result = binned(table, defn, args.output, args.input, args.bins, args.above)
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    with pd.option_context("display.width", 160, "display.float_format", lambda v: f"{v:.6g}"):
        print(f"{args.output} by {args.input} ({int(result['runs'].sum())} A and B draws):")
        print(result.to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
