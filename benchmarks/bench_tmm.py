"""TMM throughput on paper_2019 case 1: one JSON line per batch size. Same as `miclic bench`.

    python benchmarks/bench_tmm.py [--batch 1 64 512] [--arch cpu|cuda] [--repeat N]
"""

import argparse
import sys

from miclic.commands.bench import add_arguments, main

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(parser)
    sys.exit(main(parser.parse_args()))
