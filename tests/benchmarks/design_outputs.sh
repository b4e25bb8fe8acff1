#!/usr/bin/env bash
# Writes the outputs of a fixed set of `avs design` / `avs optimize` runs with the binary $1 into
# the folder $2, so that two builds can be compared (tests/benchmarks/compare_outputs.py): every
# optimisation of the sweeps must leave these numbers unchanged (issue 15).
#   tests/benchmarks/design_outputs.sh build/apps/avs /tmp/after
# Heads: TRICLOPS (paper grid) and tests/data/skew-head.yaml (skewed axes, a fixed offset link, a
# prismatic slide, cameras on different links), datasets/heads/parallel-pan-tilt.yaml.
set -euo pipefail
cd "$(dirname "$0")/../.."
avs="$1"
out="$2"
mkdir -p "$out"
t=datasets/heads/triclops.yaml
t1=datasets/plans/triclops-table1.yaml
s=tests/data/skew-head.yaml
sp=tests/data/skew-plans.yaml
p=datasets/heads/parallel-pan-tilt.yaml
pp=datasets/plans/parallel-pan-tilt.yaml
run() {
  local name="$1"
  shift
  local status=0
  "$avs" "$@" --progress never --threads 2 >"$out/$name.txt" 2>"$out/$name.err" || status=$?
  # 1 is a result (an infeasible requirement, a FAIL), and is compared; anything else stops here
  echo "$status" >"$out/$name.status"
  [ "$status" -le 1 ] || { echo "$name: exit status $status" >&2; exit "$status"; }
}
run triclops-paper design --head $t --plans $t1 --mode paper --mc_samples 0 --json "$out/triclops-paper.json" --csv "$out/triclops-paper.csv"
run triclops-worst design --head $t --plans $t1 --mode worst --mc_samples 50 --json "$out/triclops-worst.json" --csv "$out/triclops-worst.csv"
run triclops-eq20 design --head $t --plans $t1 --mode worst --model eq20 --steps tilt=2,vergence=2 --mc_samples 20 --json "$out/triclops-eq20.json"
run skew-paper design --head $s --plans $sp --mode paper --mc_samples 0 --json "$out/skew-paper.json" --csv "$out/skew-paper.csv"
run skew-worst design --head $s --plans $sp --mode worst --mc_samples 30 --json "$out/skew-worst.json" --csv "$out/skew-worst.csv"
run skew-exact design --head $s --plans $sp --mode worst --model exact --mc_samples 10 --json "$out/skew-exact.json"
run parallel-worst design --head $p --plans $pp --mode worst --json "$out/parallel-worst.json" --csv "$out/parallel-worst.csv"
run skew-optimize optimize --head $s --plans $sp --compare $sp --requirement 4% --mode worst \
  --curve_points 3 --out "$out/skew-optimal.yaml" --json "$out/skew-optimize.json"
run skew-optimize-paper optimize --head $s --plans $sp --compare $sp --requirement 4% --mode paper \
  --curve_points 3 --out "$out/skew-optimal-paper.yaml" --json "$out/skew-optimize-paper.json"
run skew-optimize-statistical optimize --head $s --plans $sp --requirement 8% --mode statistical \
  --mc_samples 20 --curve_points 2 --out "$out/skew-optimal-statistical.yaml" --json "$out/skew-optimize-statistical.json"
# apps/run-main's optimize command (the main job's longest step)
run triclops-optimize optimize --head $t --plans datasets/plans/triclops-optimize.yaml --compare $t1 \
  --requirement plan:1 --mode paper --optimize_steps tilt=2,vergence=2 --curve_points 6 \
  --out "$out/triclops-optimal.yaml" --json "$out/triclops-optimize.json"
