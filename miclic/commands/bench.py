"""`miclic bench`: TMM throughput, one JSON line per batch size (see tmm_taichi/bench.py); with
-o DIR the same lines also go to DIR/bench.jsonl."""

import json
from pathlib import Path

from .argtypes import positive_int


def add_arguments(p):
    p.add_argument("--batch", type=positive_int, nargs="+", default=[1, 64, 512], help="batch sizes (default 1 64 512)")
    p.add_argument("--arch", default="cpu", choices=["cpu", "cuda"], help="Taichi backend (default cpu)")
    p.add_argument("--case", type=int, default=1, choices=[1, 2, 3, 4], help="paper thrust case (default 1)")
    p.add_argument("--repeat", type=positive_int, default=1, help="launches per batch size; the best is reported")
    p.add_argument("--threads", type=positive_int, default=None, help="CPU threads (default: all cores)")
    p.add_argument("--end", default="impact", choices=["impact", "rest"],
                   help="integration.end of the workload (default impact: comparable with earlier figures)")
    p.add_argument("-o", "--out", type=Path, default=None, metavar="DIR",
                   help="also write the records to DIR/bench.jsonl (default: stdout only)")


def main(args) -> int:
    path = None
    if args.out is not None:
        from .outdir import check_writable
        path = check_writable(args.out) / "bench.jsonl"
    from tmm_taichi.bench import bench

    records = []
    for record in bench(args.batch, args.arch, args.case, args.repeat, args.threads, args.end):
        print(json.dumps(record), flush=True)
        records.append(record)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("".join(json.dumps(r) + "\n" for r in records), encoding="utf-8")
    return 0
