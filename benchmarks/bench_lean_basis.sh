#!/bin/bash
# One benchmark run for the lean-basis / fast-maxima targets: the old commit (worktree OLD) and this
# tree (NEW), same machine, same session, each command under benchmarks/memtree.py (peak RSS and PSS
# summed over the process tree).  Cold = a fresh, empty modal cache folder.  Steps: gemm, old_/new_modes,
# old_/new_stress (cold, then a warm second seed), maxima, reuse, old_/new_full (full reproduction).
#   git worktree add /tmp/old <previous commit>
#   OLD=/tmp/old NEW=. OUT=/tmp/lean-basis PY=.venv/bin/python benchmarks/bench_lean_basis.sh [steps...]
set -u
OLD=${OLD:?set OLD to a worktree of the previous commit}; NEW=${NEW:-.}; OUT=${OUT:-/tmp/lean-basis}
PY=${PY:-.venv/bin/python}
mkdir -p "$OUT"
STEPS=${*:-"gemm new_stress new_modes maxima old_stress reuse"}
run() {  # label tree cache -- args
  local label=$1 tree=$2 cache=$3; shift 3
  SLABTRACK_CACHE_DIR=$cache PYTHONPATH=$tree/src $PY $NEW/benchmarks/memtree.py --label "$label" \
    --json "$OUT/$label.json" -- "$(dirname "$PY")/slabtrack" "$@" 2>>"$OUT/$label.stderr"
  tail -1 "$OUT/$label.stderr"
}
for s in $STEPS; do case $s in
gemm) $PY -c "
import numpy as np, time, json
a=np.random.default_rng(0).standard_normal((4096,4096)).astype(np.float32); b=a.copy(); a@b
t=time.perf_counter(); [a@b for _ in range(5)]; dt=(time.perf_counter()-t)/5
print(json.dumps({'gemm_f32_4096_gflops': 2*4096**3/dt/1e9}))" | tee "$OUT/gemm.json";;
old_modes) rm -rf "$OUT/c-old-modes"; run old-modes-cold $OLD "$OUT/c-old-modes" modes --element-size 0.11 --json;;
new_modes) rm -rf "$OUT/c-new-modes"; run new-modes-cold $NEW "$OUT/c-new-modes" modes --element-size 0.11 --json;;
old_stress) rm -rf "$OUT/c-old-stress"; run old-stress-cold $OLD "$OUT/c-old-stress" stress --seed 1 --json
            run old-stress-warm $OLD "$OUT/c-old-stress" stress --seed 2 --json;;
new_stress) rm -rf "$OUT/c-new-stress"; run new-stress-cold $NEW "$OUT/c-new-stress" stress --seed 1 --json
            run new-stress-warm $NEW "$OUT/c-new-stress" stress --seed 2 --json;;
maxima) SLABTRACK_CACHE_DIR="$OUT/c-new-stress" PYTHONPATH=$NEW/src $PY $NEW/benchmarks/memtree.py --label maxima \
          --json "$OUT/maxima.json" -- $PY $NEW/benchmarks/bench_stress_maxima.py --seed 2 --strides 4 8 \
          --safety 2 --points 16 64 2>>"$OUT/maxima.stderr";;
# The full reproduction with the OLD commit's plan (its examples/paper.toml: no sections added since), cold:
# each run writes to its own folder, whose modal cache starts empty.
old_full) rm -rf "$OUT/full-old" "$OUT/c-old-full"; run old-full-cold $OLD "$OUT/c-old-full" reproduce \
            --config "$OLD/examples/paper.toml" --out "$OUT/full-old" --json;;
new_full) # the old plan: sections added since are off (the large-sample columns of Tables 6–7 default to 50 2D
          # and 20 3D realisations per cell)
          sed '/^dynamics_model = /a large_sample_realisations_2d = 0\nlarge_sample_realisations_3d = 0' \
            "$OLD/examples/paper.toml" > "$OUT/paper_old_plan.toml"
          rm -rf "$OUT/full-new" "$OUT/c-new-full"; run new-full-cold $NEW "$OUT/c-new-full" reproduce \
            --config "$OUT/paper_old_plan.toml" --out "$OUT/full-new" --json;;
reuse) rm -rf "$OUT/c-reuse"; mkdir -p "$OUT/c-reuse"; SLABTRACK_CACHE_DIR="$OUT/c-reuse" PYTHONPATH=$NEW/src \
          $PY $NEW/benchmarks/bench_reuse.py --designs t1=0.20 > "$OUT/reuse.json" 2>>"$OUT/reuse.stderr";;
esac; done
