"""The same kernel on a GPU (CUDA), when this machine has one: results agree with the CPU.

Taichi holds one arch per process, so the GPU run is a subprocess. Skipped without nvidia-smi."""

import json
import shutil
import subprocess
import sys

import pytest

from conftest import paper

SCRIPT = """
import json, miclic, tmm_taichi
scs = [miclic.load_scenario("paper_2019", {"thrust.case": c}) for c in (1, 2, 3, 4)]
res = tmm_taichi.simulate_batch(scs, arch="cuda")
print(json.dumps(res.summary[["status", "range_m", "flight_time_s", "peak_tension_N", "segments_at_burnout"]]
                 .astype({"segments_at_burnout": float}).to_dict(orient="list")))
"""


@pytest.mark.skipif(shutil.which("nvidia-smi") is None, reason="no NVIDIA GPU on this machine")
def test_cuda_matches_cpu(tmm):
    run = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    gpu = json.loads(run.stdout.strip().splitlines()[-1])
    cpu = tmm.simulate_batch([paper(c) for c in (1, 2, 3, 4)]).summary
    assert gpu["status"] == list(cpu["status"])
    assert gpu["segments_at_burnout"] == [float(v) for v in cpu["segments_at_burnout"]]
    for key in ("range_m", "flight_time_s", "peak_tension_N"):
        # the GPU may contract multiply-adds differently: agree far inside the physics tolerances
        assert gpu[key] == pytest.approx(list(cpu[key]), rel=1e-9), key
