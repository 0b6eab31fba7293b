"""TMM results against the stored golden table (see tests/golden.py for when to regenerate)."""

import numpy as np
import pandas as pd

from golden import DATA, KEYS, compute


def test_results_match_golden_table(tmm):
    want = pd.read_csv(DATA)
    got = compute()
    assert list(got["case"]) == list(want["case"])
    assert list(got["status"]) == list(want["status"])
    for key in KEYS:
        a = pd.to_numeric(got[key], errors="coerce").to_numpy(dtype=float)
        b = want[key].to_numpy(dtype=float)
        # 1e-9: far above run-to-run rounding (results are deterministic), far below any model change
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12, equal_nan=True, err_msg=key)
