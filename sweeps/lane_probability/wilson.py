"""The Wilson score interval of a binomial proportion (Wilson 1927).

For k successes in n independent trials the interval holds every p whose score test does not
reject at level 1 - confidence: |k/n - p| <= z sqrt(p (1 - p) / n), z the standard normal
quantile at (1 + confidence) / 2. Solving that quadratic in p gives the closed form

    centre = (p_hat + z^2 / (2 n)) / (1 + z^2 / n)
    half   = z / (1 + z^2 / n) * sqrt(p_hat (1 - p_hat) / n + z^2 / (4 n^2)),   p_hat = k / n.

SciPy computes it (`scipy.stats.binomtest(k, n).proportion_ci(method="wilson")`); this module
only checks the counts and keeps the estimate with it. Unlike the Wald interval
p_hat +- z sqrt(p_hat (1 - p_hat) / n) it stays inside [0, 1] and has a non-zero width at k = 0
or k = n, and its coverage stays near the nominal level down to small n
(Brown, Cai and DasGupta 2001, "Interval estimation for a binomial proportion", Statistical
Science 16(2)). Example: n = 100, k = 50 gives (0.4038, 0.5962) at 95 %.
"""

from __future__ import annotations

from typing import NamedTuple


class Interval(NamedTuple):
    """A proportion's estimate k / n and its Wilson interval [low, high] at `confidence`."""

    k: int
    n: int
    p: float
    low: float
    high: float
    confidence: float


def wilson_interval(k: int, n: int, confidence: float = 0.95) -> Interval:
    """The Wilson score interval of k successes in n trials (n >= 1, 0 <= k <= n)."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"n = {n!r} is invalid: must be an integer >= 1 (the number of trials)")
    if isinstance(k, bool) or not isinstance(k, int) or not 0 <= k <= n:
        raise ValueError(f"k = {k!r} is invalid: must be an integer between 0 and n = {n} (the successes)")
    if isinstance(confidence, bool) or not isinstance(confidence, (int, float)) or not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence!r} is invalid: must be a number between 0 and 1 (e.g. 0.95)")
    from scipy.stats import binomtest  # here, not at import: scipy.stats takes 0.7 s to load, and every
    # `miclic` command and figure worker imports this module through sweeps.definition
    ci = binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
    return Interval(k=k, n=n, p=k / n, low=float(ci.low), high=float(ci.high), confidence=float(confidence))
