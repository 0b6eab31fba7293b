#!/usr/bin/env bash
# Instructions per segment-stage of the TMM kernel, counted exactly by callgrind (timings on this
# machine drift by 2x; instruction counts do not).
#
#   bash benchmarks/count_instructions.sh              # t = 0.5 to 1.0 s: deployment, ~35 segments
#   T1=3.0 T2=3.5 bash benchmarks/count_instructions.sh  # the whole line out, 150 segments
#
# Runs one group (4 copies on the CPU) of paper_2019 case 1 to t_max = T1 and to T2 under
# valgrind's callgrind (a few minutes each)
# and divides the difference in instructions of the JIT-compiled kernel (and, apart, of libm) by
# the difference in segment-stages, so start-up and compilation cancel out. Needs valgrind.
set -euo pipefail
cd "$(dirname "$0")/.."
py=$(python3 -c 'import sys; print(sys.executable)')  # the real interpreter, not a pyenv shim
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cat > "$tmp/run.py" <<'PY'
import sys
import miclic
from tmm_taichi import runtime
from tmm_taichi.driver import simulate_batch
runtime.init("cpu", cpu_threads=1, offline_cache=True)
sc = miclic.load_scenario("paper_2019", {"thrust.case": 1, "integration.t_max": float(sys.argv[1])})
print("segment_stages", simulate_batch([sc] * runtime.lanes()).segment_stages)  # one full group
PY
"$py" "$tmp/run.py" ${T1:-0.5} > /dev/null  # fill Taichi's offline cache first
for t in ${T1:-0.5} ${T2:-1.0}; do
  valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.$t" "$py" "$tmp/run.py" "$t" > "$tmp/log.$t" 2>&1
  ss=$(awk '/^segment_stages/ {print $2}' "$tmp/log.$t")
  # JIT code has no symbols and no object file: callgrind lists it as ???:0x... [???]
  jit=$(callgrind_annotate --threshold=100 "$tmp/cg.$t" | awk '/\?\?\?:0x[0-9a-f]+ \[\?\?\?\]/ {gsub(",", "", $1); s += $1} END {print s + 0}')
  libm=$(callgrind_annotate --threshold=100 "$tmp/cg.$t" | awk '/libm\.so/ {gsub(",", "", $1); s += $1} END {print s + 0}')
  echo "$t $ss $jit $libm"
done | awk '{ss[NR] = $2; jit[NR] = $3; lm[NR] = $4}
  END {d = ss[2] - ss[1]; printf "{\"kernel_instructions_per_segment_stage\": %.1f, \"libm_instructions_per_segment_stage\": %.1f, \"segment_stages\": %d}\n", (jit[2] - jit[1]) / d, (lm[2] - lm[1]) / d, d}'
