#!/usr/bin/python3
"""Whole-process timing of `avs design` against its baselines (issue 15), in alternating runs.

Runs each command `--runs` times, interleaved (A B C A B C ...), so load changes on a shared
machine hit all of them alike; prints per command the median CPU time (user + sys of the child)
and wall time, the ratios to the first command, and the load average before and after.
`avs help` is timed too: its CPU is the process start-up (shared libraries), and the "net" column
subtracts its median from every avs command.

  tests/benchmarks/time_design.py --avs build/apps/avs [--base OLD_AVS] [--kdl build/tests/benchmarks/kdl_sweep] [--runs 7]
"""
import argparse
import os
import resource
import statistics
import subprocess
import time

HEAD = "datasets/heads/triclops.yaml"
PLANS = "datasets/plans/triclops-table1.yaml"


def design(avs, mode):
    return [avs, "design", "--head", HEAD, "--plans", PLANS, "--mode", mode, "--model", "first-order",
            "--mc_samples", "0", "--threads", "1", "--progress", "never"]


def run(cmd):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime, wall


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--avs", required=True)
    ap.add_argument("--base", help="a build of the previous avs, for the before/after ratio")
    ap.add_argument("--kdl", help="build/tests/benchmarks/kdl_sweep")
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--worst", action="store_true", help="also time --mode worst")
    a = ap.parse_args()
    os.chdir(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
    cmds = {"avs design paper": design(a.avs, "paper")}
    if a.worst:
        cmds["avs design worst"] = design(a.avs, "worst")
    if a.base:
        cmds["base avs design paper"] = design(a.base, "paper")
        if a.worst:
            cmds["base avs design worst"] = design(a.base, "worst")
    cmds["numpy_sweep.py"] = ["/usr/bin/python3", "tests/benchmarks/numpy_sweep.py", HEAD, PLANS]
    if a.kdl:
        cmds["kdl_sweep"] = [a.kdl, HEAD, PLANS]
    cmds["avs help (start-up)"] = [a.avs, "help"]
    if a.base:
        cmds["base avs help (start-up)"] = [a.base, "help"]
    load0 = os.getloadavg()
    times = {k: [] for k in cmds}
    for _ in range(a.runs):
        for k, c in cmds.items():
            times[k].append(run(c))
    load1 = os.getloadavg()
    med = {k: (statistics.median(t[0] for t in v), statistics.median(t[1] for t in v)) for k, v in times.items()}
    startup = med["avs help (start-up)"][0]
    base_startup = med.get("base avs help (start-up)", (startup, 0))[0]
    print(f"{a.runs} alternating runs; load average before {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}, "
          f"after {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}")
    print(f"{'command':28s} {'CPU s':>8s} {'wall s':>8s} {'net CPU s':>10s}")
    for k, (cpu, wall) in med.items():
        net = cpu - (base_startup if k.startswith("base") else startup) if "avs design" in k else cpu
        print(f"{k:28s} {cpu:8.3f} {wall:8.3f} {net:10.3f}")
    ours = med["avs design paper"][0]
    ours_net = ours - startup
    print("ratios (CPU; 'net' = avs minus its start-up, i.e. without the OpenCV/GDAL libraries):")
    for k in ("numpy_sweep.py", "kdl_sweep"):
        if k in med:
            print(f"  {k} / avs design paper: {med[k][0] / ours:6.2f} x (net {med[k][0] / ours_net:6.2f} x)")
    if a.base:
        print(f"  base / avs design paper: {med['base avs design paper'][0] / ours:6.2f} x")
        if a.worst:
            w, bw = med["avs design worst"][0], med["base avs design worst"][0]
            print(f"  base / avs design worst: {bw / w:6.2f} x (net {(bw - base_startup) / (w - startup):6.2f} x)")


main()
