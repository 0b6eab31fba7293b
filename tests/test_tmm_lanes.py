"""Lanes: four simulations per CPU thread give bit for bit what one simulation per thread gives.

lanes = 1 on the CPU is also the kernel as a GPU compiles it (scalarised, one simulation per
thread), so this checks the GPU's configuration on a machine without one. Taichi keeps one
runtime per process, hence the subprocess."""

import pickle
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from conftest import chain, paper


def _batch():
    scs = [paper(case, **{"integration.t_max": 1.2, "launch.elevation_deg": 30.0 + 5 * case,
                          "outputs.history_every": 4, "outputs.phi_segments": [1, 30]})
           for case in (1, 2, 3, 4)]
    scs.insert(2, chain(6, **{"integration.t_max": 0.3}))
    # version 3 to the end of the run: impact, rest, a static pull-out force, a rope that breaks
    short = {"line.sections[0].length": 20.0, "line.sections[1].length": 10.0, "outputs.history_every": 20,
             "outputs.phi_segments": [1, 30]}
    scs.append(paper(4, **short, **{"pullout.static_force": 200.0, "arrest.break_load": 1.5e4}))
    scs.append(paper(1, **short, **{"integration.end": "rest", "integration.t_max": 12.0}))
    return scs  # 7 simulations: a full group of 4 and one group with 1 empty lane


def test_one_lane_per_thread_matches_four(tmm, tmp_path):
    from tmm_taichi.runtime import lanes

    assert lanes() == 4
    four = tmm.simulate_batch(_batch(), history=True)
    script = textwrap.dedent(f"""
        import pickle, sys
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        import tmm_taichi
        from test_tmm_lanes import _batch
        tmm_taichi.init("cpu", lanes=1)
        res = tmm_taichi.simulate_batch(_batch(), history=True)
        pickle.dump((res.summary, res.histories, res.snapshots), open({str(tmp_path / "one.pkl")!r}, "wb"))
    """)
    subprocess.run([sys.executable, "-c", script], check=True, timeout=300)
    summary, histories, snapshots = pickle.load(open(tmp_path / "one.pkl", "rb"))
    pd.testing.assert_frame_equal(summary, four.summary, check_exact=True)
    assert four.summary["status"].tolist() == ["t_max"] * 5 + ["ok", "ok"]
    assert four.summary["laydown_far_m"].iloc[5:].notna().all()
    for k, hist in histories.items():
        pd.testing.assert_frame_equal(hist, four.histories[k], check_exact=True)
    for k, shapes in snapshots.items():
        assert shapes.keys() == four.snapshots[k].keys()
        for name, pts in shapes.items():
            np.testing.assert_array_equal(pts, four.snapshots[k][name])


def test_lanes_must_be_a_supported_width():
    from tmm_taichi import runtime

    with pytest.raises(ValueError, match="lanes = 3 is invalid"):
        runtime.init("cpu", lanes=3)
