"""`miclic reproduce`: regenerate the paper's figures 3-10 and its reported numbers.

A thin wrapper over `sweeps.reproduce`: runs the four paper flights, the validation chain (timing
against N and the N = 100 angles with the Kane and Exudyn references), a small sensitivity sweep,
and writes REPRODUCTION.md with its figures: into ./results/reproduce by default (or -o DIR);
only --write-docs writes docs/REPRODUCTION.md and docs/figures/ (tracked files; run from the
repository root).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

DOCS = Path("docs")
DEFAULT_OUT = Path("results/reproduce")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = (
        "writes: REPRODUCTION.md, figures/repro_fig3_timing.png ... repro_fig10_tail_acceleration.png,\n"
        "figures/repro_sensitivity.png and the data behind them (figures/repro_*.csv)\n\n"
        "examples:\n"
        "  miclic reproduce                 # results/reproduce/REPRODUCTION.md (about 3-5 minutes on 2 cores)\n"
        "  miclic reproduce --write-docs    # docs/REPRODUCTION.md and docs/figures/ (tracked files)\n"
        "  miclic reproduce -o out/repro\n"
        "  miclic reproduce --quick --out /tmp/repro   # reduced run (under a minute), not the reproduction")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("-o", "--out", type=Path, default=None, metavar="DIR",
                       help=f"write DIR/REPRODUCTION.md and DIR/figures/ (default: {DEFAULT_OUT})")
    where.add_argument("--write-docs", "--docs", dest="write_docs", action="store_true",
                       help="write docs/REPRODUCTION.md and docs/figures/ (the repository's tracked files)")
    parser.add_argument("--quick", action="store_true",
                        help="reduced run: flights to 4 s, short timing and chain runs, two sensitivity parameters")
    parser.add_argument("--no-exudyn", action="store_true", help="leave the Exudyn reference out of Figs. 3 and 4")
    parser.add_argument("--no-kane", action="store_true", help="leave the Kane reference out of Figs. 3 and 4")
    parser.add_argument("--n-lhs", type=int, default=None, metavar="N",
                        help="Latin-hypercube points of the sensitivity search (default 32; quick 4)")
    parser.add_argument("--n-refine", type=int, default=None, metavar="N",
                        help="refinement points about the best one (default 16; quick 0)")
    parser.add_argument("--seed", type=int, default=1, help="seed of the sensitivity search (default 1)")
    parser.add_argument("--arch", default=None, choices=["cpu", "cuda"], help="Taichi backend for TMM (default cpu)")


def settings_from_args(args):
    from sweeps.reproduce import Settings

    over = {"seed": args.seed, "arch": args.arch}
    if args.n_lhs is not None:
        over["n_lhs"] = args.n_lhs
    if args.n_refine is not None:
        over["n_refine"] = args.n_refine
    s = Settings.quick_settings(**over) if args.quick else Settings(**over)
    drop = {name for name, flag in (("kane", args.no_kane), ("exudyn", args.no_exudyn)) if flag}
    if drop:
        from dataclasses import replace

        s = replace(s, timing_solvers=tuple(x for x in s.timing_solvers if x not in drop),
                    chain_references=tuple(x for x in s.chain_references if x not in drop))
    return s


def command_line(args) -> str:
    parts = ["miclic reproduce"]
    if args.write_docs:
        parts.append("--write-docs")
    elif args.out is not None:
        parts.append(f"--out {args.out}")
    if args.quick:
        parts.append("--quick")
    for flag in ("no_exudyn", "no_kane"):
        if getattr(args, flag):
            parts.append("--" + flag.replace("_", "-"))
    for opt in ("n_lhs", "n_refine"):
        if getattr(args, opt) is not None:
            parts.append(f"--{opt.replace('_', '-')} {getattr(args, opt)}")
    if args.seed != 1:
        parts.append(f"--seed {args.seed}")
    return " ".join(parts)


def main(args) -> int:
    from sweeps.reproduce import reproduce

    from .outdir import check_writable

    out = check_writable(DOCS if args.write_docs else (args.out if args.out is not None else DEFAULT_OUT))
    page = reproduce(out, settings_from_args(args), command=command_line(args),
                     progress=lambda msg: print(f"  {msg}", file=sys.stderr))
    print(f"wrote {page}")
    return 0
