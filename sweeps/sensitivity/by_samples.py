"""How a finished Sobol study's intervals narrowed with N: the study analysed again on its own
first rows, at N, N/2, N/4, ... down to a smallest N.

    python -m sweeps.sensitivity.by_samples results/sensitivity [--smallest 1024]

The rows of a Saltelli design at N are the first N (D + 2) rows of the design at 2N (the
property that lets `--resume` grow a study), so each smaller N needs no flight. The analysis
checks that the rows are that N's own design points (`analyze` refuses a table that is not), so
a design without this property is refused rather than mis-read. The full widths (2 conf) of the
widest ST and S1 intervals of each output are what `design.samples` has to bring under
MAX_WIDTH (docs/SENSITIVITY.md, "The run").
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

import pandas as pd

from miclic import ScenarioError

from ..definition import SweepDefinition
from ..storage import results_with_definition
from .analysis import analyze

COLUMNS = ("samples", "runs", "output", "widest_ST", "widest_ST_input", "widest_S1", "widest_S1_input")


def widest_by_samples(table: pd.DataFrame, defn: SweepDefinition, smallest: int = 1024) -> pd.DataFrame:
    """Per N from `smallest` up to the study's own (powers of 2) and per analysed output: the
    full width of its widest ST and S1 interval (1, a share of the variance) and the input it
    belongs to; the study's table analysed on its first N (D + 2) rows."""
    if defn.design != "sobol":
        raise ScenarioError(f"design.kind = {defn.design!r} is invalid for widest_by_samples: must be 'sobol'")
    if not (2 <= smallest <= defn.samples):
        raise ScenarioError(f"smallest = {smallest!r} is invalid: must be between 2 and the study's "
                            f"samples = {defn.samples}")
    ns, n = [], defn.samples
    while n >= smallest:
        ns.append(n)
        n //= 2
    rows = []
    for n in reversed(ns):
        part_defn = dataclasses.replace(defn, samples=n)
        part = table[table["sim_id"] < part_defn.n_runs]
        res = analyze(part, part_defn)
        for out in res.analysed:
            t = res.table(out)
            st, s1 = t["ST_conf"].idxmax(), t["S1_conf"].idxmax()
            rows.append((n, part_defn.n_runs, out, 2 * t.at[st, "ST_conf"], t.at[st, "input"],
                         2 * t.at[s1, "S1_conf"], t.at[s1, "input"]))
    return pd.DataFrame(rows, columns=list(COLUMNS))


def markdown(widest: pd.DataFrame) -> str:
    """The widest ST interval per output (columns) and N (rows), the widest per N in bold."""
    wide = widest.pivot(index=["samples", "runs"], columns="output", values="widest_ST")
    wide = wide[list(dict.fromkeys(widest["output"]))]
    lines = ["| N (flights) | " + " | ".join(wide.columns) + " |", "|---" * (len(wide.columns) + 1) + "|"]
    for (n, runs), row in wide.iterrows():
        top = row.max()
        cells = [f"**{v:.3f}**" if v == top else f"{v:.3f}" for v in row]
        lines.append(f"| {n} ({runs}) | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sweeps.sensitivity.by_samples", description=__doc__.split("\n\n")[0])
    parser.add_argument("results", help="a finished Sobol sweep's directory or its results.parquet")
    parser.add_argument("--smallest", type=int, default=1024, help="the smallest N analysed (default 1024)")
    parser.add_argument("--csv", help="also write the long table (COLUMNS) to this CSV file")
    args = parser.parse_args(argv)
    try:
        table, defn = results_with_definition(args.results, None, "by_samples")
        widest = widest_by_samples(table, defn, args.smallest)
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(markdown(widest), end="")
    if args.csv:
        widest.to_csv(args.csv, index=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
