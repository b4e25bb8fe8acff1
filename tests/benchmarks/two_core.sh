#!/usr/bin/env bash
# Issue 15's figures in one run, for docs/performance.md: run it on an IDLE machine (the load
# average is printed before and after every part; a figure taken with no free core says nothing
# about two threads).
#
#   tests/benchmarks/two_core.sh [BUILD_DIR [BASE_AVS]] > two-core.md
#
# BUILD_DIR (default build) must hold apps/avs (+ its module) and tests/benchmarks/* (Release,
# AVS_BUILD_BENCHMARKS=ON; kdl_sweep needs liborocos-kdl-dev). BASE_AVS: an older avs for the
# before/after ratios (e.g. /work/wt/design-speed-base/avs). Prints Markdown tables:
#   1. two threads against one, wall time (Google Benchmark, UseRealTime, medians of 5):
#      the sweeps (paper signs; worst signs + RSS), detection, identification; goal >= 1.7x;
#      the six-plan study and the identification again with the pool spinning 50 us;
#   1b. a ParallelFor call's cost on the worker pool against threads started per call (the old
#      way, kept for calls made while the pool is busy), and the identification both ways;
#   2. `avs design` against the numpy and Orocos-KDL baselines and BASE_AVS, whole processes,
#      CPU time, alternating runs (tests/benchmarks/time_design.py);
#   3. `avs identify` on datasets/triclops-sim, whole process, CPU and peak RSS (alternate);
#   4. apps/run-main after the build, wall time (goal < 30 s).
# Nothing in the source tree is written except datasets/triclops-sim/detections.yaml (the
# detections cache, git-ignored) when it is missing.
set -euo pipefail
cd "$(dirname "$0")/../.."
build="${1:-build}"
base="${2:-}"
bench="$build/tests/benchmarks"
avs="$build/apps/avs"
reps="${REPS:-5}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
for b in sweep_benchmark detect_benchmark identify_benchmark alternate; do
  [ -x "$bench/$b" ] || { echo "two_core.sh: $bench/$b missing: build it first" >&2; exit 2; }
done
[ -x "$avs" ] || { echo "two_core.sh: $avs missing" >&2; exit 2; }
load() { cut -d' ' -f1-3 /proc/loadavg; }

echo "# issue 15 figures: $(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores, $(uname -m), git $(git rev-parse --short HEAD 2>/dev/null || echo '?')"
echo
[ -f datasets/triclops-sim/detections.yaml ] || "$avs" detect --dataset=datasets/triclops-sim --progress=never >/dev/null

echo "## 1. Two threads against one (wall time, medians of $reps)"
echo
echo "| benchmark | 1 thread | 2 threads | speed-up | load before / after |"
echo "|---|---|---|---|---|"
bm() {  # name program filter [VAR=value: an environment setting for this run]
  local name="$1" prog="$2" filter="$3" setting="${4:-}" l0
  l0="$(load)"
  env ${setting:+"$setting"} "$bench/$prog" --benchmark_filter="$filter" --benchmark_repetitions="$reps" \
    --benchmark_report_aggregates_only=true --benchmark_format=json >"$tmp/$prog.json" 2>/dev/null
  /usr/bin/python3 - "$tmp/$prog.json" "$name" "$l0" "$(load)" <<'EOF'
import json, sys
runs = json.load(open(sys.argv[1]))["benchmarks"]
med, single = {}, {}
scale = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}
for b in runs:
    arg = b["run_name"].split("/")[1]  # BM_X/threads[/real_time...]
    t = b["real_time"] * scale[b["time_unit"]]
    if b.get("aggregate_name") == "median":
        med[arg] = t
    elif b.get("run_type") == "iteration":
        single[arg] = t  # one repetition: no aggregates
med = med or single
if "1" in med and "2" in med:
    print(f"| {sys.argv[2]} | {med['1']:.1f} ms | {med['2']:.1f} ms | **{med['1'] / med['2']:.2f}x** | {sys.argv[3]} / {sys.argv[4]} |")
else:
    print(f"| {sys.argv[2]} | (not run: {sorted(med)}) | | | |")
EOF
}
bm "sweep, first order, paper signs (TRICLOPS 187 x 177)" sweep_benchmark 'BM_SweepFirstOrder/'
bm "six-plan paper study + rankings (avs design --mode paper's StudyPlans)" sweep_benchmark 'BM_StudyPlansPaper/'
bm "sweep, first order, worst signs + RSS" sweep_benchmark 'BM_SweepFirstOrderWithWorstAndRss/'
bm "detection, datasets/triclops-sim (90 images)" detect_benchmark 'DetectShippedDataset/'
bm "identification, datasets/triclops-sim" identify_benchmark 'BM_IdentifyTriclopsSim/'
# The worker pool's optional spin-then-block (model/parallel.cc, off by default): whether a
# 50 us watch before sleeping helps on an idle machine, where the other vCPU halts at once.
bm "six-plan study, pool spinning 50 us (AVS_POOL_SPIN_US=50)" sweep_benchmark 'BM_StudyPlansPaper/' AVS_POOL_SPIN_US=50
bm "identification, pool spinning 50 us (AVS_POOL_SPIN_US=50)" identify_benchmark 'BM_IdentifyTriclopsSim/' AVS_POOL_SPIN_US=50
echo

echo "## 1b. What a ParallelFor call costs: the pool against threads started per call (medians of $reps)"
echo
echo "| benchmark | wall | CPU (calling thread; identify: process) | load before / after |"
echo "|---|---|---|---|"
each() {  # program filter [VAR=value]
  local prog="$1" filter="$2" setting="${3:-}" l0
  l0="$(load)"
  env ${setting:+"$setting"} "$bench/$prog" --benchmark_filter="$filter" --benchmark_repetitions="$reps" \
    --benchmark_report_aggregates_only=true --benchmark_format=json >"$tmp/$prog.each.json" 2>/dev/null
  /usr/bin/python3 - "$tmp/$prog.each.json" "$setting" "$l0" "$(load)" <<'EOF'
import json, sys
scale = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}
for b in json.load(open(sys.argv[1]))["benchmarks"]:
    if b.get("aggregate_name", "median") != "median":
        continue
    name = b["run_name"] + (f" ({sys.argv[2]})" if sys.argv[2] else "")
    w, c = (b[k] * scale[b["time_unit"]] for k in ("real_time", "cpu_time"))
    fmt = lambda us: f"{us:.1f} us" if us < 1e4 else f"{us / 1e3:.1f} ms"
    print(f"| {name} | {fmt(w)} | {fmt(c)} | {sys.argv[3]} / {sys.argv[4]} |")
EOF
}
each sweep_benchmark 'BM_ParallelForCall'
each sweep_benchmark 'BM_ParallelForCall/2' AVS_POOL_SPIN_US=50
each identify_benchmark 'BM_IdentifyTriclopsSim(OwnThreads)?/2'
echo

echo "## 2. avs design against the baselines (whole processes, CPU, alternating runs)"
echo
echo '```'
args=(--avs "$avs" --runs "${RUNS:-7}" --worst)
[ -x "$bench/kdl_sweep" ] && args+=(--kdl "$bench/kdl_sweep")
[ -n "$base" ] && args+=(--base "$base")
/usr/bin/python3 tests/benchmarks/time_design.py "${args[@]}"
echo '```'
echo

echo "## 3. avs identify datasets/triclops-sim (whole process, alternating runs of ${RUNS:-7})"
echo
l0="$(load)"
cmds=(now-1-thread "$avs" identify --dataset=datasets/triclops-sim --threads=1 --progress=never "--out=$tmp/a.yaml"
      -- now-2-threads "$avs" identify --dataset=datasets/triclops-sim --threads=2 --progress=never "--out=$tmp/b.yaml"
      -- startup "$avs" help)
[ -n "$base" ] && cmds+=(-- base-1-thread "$base" identify --dataset=datasets/triclops-sim --threads=1 --progress=never "--out=$tmp/c.yaml")
echo '```'
"$bench/alternate" "${RUNS:-7}" "${cmds[@]}"
echo "load before $l0, after $(load)"
echo '```'
echo

echo "## 4. apps/run-main after the build (wall time; goal < 30 s)"
echo
l0="$(load)"
start=$(date +%s.%N)
AVS_BIN="$avs" apps/run-main "$tmp/main" >"$tmp/main.log" 2>&1 || { echo "run-main failed:"; tail -5 "$tmp/main.log"; }
end=$(date +%s.%N)
printf '| run-main wall | %.1f s | load before %s, after %s |\n' "$(echo "$end - $start" | bc)" "$l0" "$(load)"
grep -E '^\(the main job took' "$tmp/main.log" || true
