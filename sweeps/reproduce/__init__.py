"""Reproduction of Khalil (2019): the paper's figures 3-10, its reported numbers beside ours, and
how those numbers move with the inputs the paper does not give.

    from sweeps import reproduce
    reproduce.reproduce("out/repro")            # figures (PNG) + REPRODUCTION.md into a folder
    reproduce.reproduce("docs", quick=True)     # fewer cases, shorter runs, smaller sensitivity set

Modules, one job each: `paper` (what the paper reports, as data), `flights` (the four TMM flights),
`validation` (chain timing and angles, reusing sweeps.crosscheck), `metrics` (the numbers and the
comparison table), `sensitivity` (one-at-a-time set and seeded search), `figures` (one plot
function per paper figure), `report` (the markdown page), `pipeline` (runs it all).
"""

from .pipeline import Settings, reproduce  # noqa: E402

__all__ = ["Settings", "reproduce"]
