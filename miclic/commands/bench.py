"""`miclic bench`: TMM throughput, one JSON line per batch size (see tmm_taichi/bench.py)."""


def add_arguments(p):
    p.add_argument("--batch", type=int, nargs="+", default=[1, 64, 512], help="batch sizes (default 1 64 512)")
    p.add_argument("--arch", default="cpu", choices=["cpu", "cuda"], help="Taichi backend (default cpu)")
    p.add_argument("--case", type=int, default=1, choices=[1, 2, 3, 4], help="paper thrust case (default 1)")
    p.add_argument("--repeat", type=int, default=1, help="launches per batch size; the best is reported")
    p.add_argument("--threads", type=int, default=None, help="CPU threads (default: all cores)")
    p.add_argument("--end", default="impact", choices=["impact", "rest"],
                   help="integration.end of the workload (default impact: comparable with earlier figures)")


def main(args) -> int:
    from tmm_taichi.bench import main as bench_main

    if any(b < 1 for b in args.batch):
        from miclic.errors import ScenarioError

        raise ScenarioError(f"--batch = {args.batch} is invalid: batch sizes must be >= 1")
    if args.threads is not None and args.threads < 1:
        from miclic.errors import ScenarioError

        raise ScenarioError(f"--threads = {args.threads} is invalid: must be >= 1")
    return bench_main(args.batch, args.arch, args.case, args.repeat, args.threads, args.end)
