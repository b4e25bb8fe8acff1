#!/usr/bin/python3
"""Compares two dumps of tests/benchmarks/identify_dump (before / after a change).

Every number must agree to a relative REL (default 1e-9), or, for an estimate or a joint offset,
to within REL_SIGMA (default 1e-6) of its sigma (a joint offset: its joint's sigma) where it has one (a converged solve stops where the
cost no longer falls by 1e-12 relative; two evaluation orders stop a hair apart), and exactly for
counts and verdicts (measured, ranks, solves, converged, down_weighted). Prints each difference
and the largest relative one per quantity kind; exits 1 if any exceeds its tolerance.
  tests/benchmarks/compare_identify.py before.txt after.txt [REL] [REL_SIGMA]
"""
import math
import sys

EXACT = ("measured[", "after.rank", "before.rank", "estimability.rank", "solves", "converged", "down_weighted")


def load(path):
    d = {}
    for line in open(path):
        case, what, value = line.split()
        d[(case, what)] = float(value)
    return d


def main():
    a, b = load(sys.argv[1]), load(sys.argv[2])
    rel = float(sys.argv[3]) if len(sys.argv) > 3 else 1e-9
    rel_sigma = float(sys.argv[4]) if len(sys.argv) > 4 else 1e-6
    bad = []
    worst = {}
    for key in sorted(set(a) | set(b)):
        if key not in a or key not in b:
            bad.append(f"{key}: only in one")
            continue
        x, y = a[key], b[key]
        if math.isnan(x) and math.isnan(y):
            continue
        kind = key[1].split("[")[0]
        r = 0.0 if x == y else abs(x - y) / max(abs(x), abs(y))
        worst[kind] = max(worst.get(kind, 0.0), r)
        if any(key[1].startswith(e) for e in EXACT):
            ok = x == y
        else:
            ok = r <= rel
            s = float("nan")
            if key[1].startswith("estimate["):
                s = a.get((key[0], "sigma" + key[1][len("estimate"):]), s)
            elif key[1].startswith("dq["):  # a frame's joint offset: its joint's reading sigma
                s = a.get((key[0], "joint_sigma[" + key[1].split("[")[2]), s)
            ok = ok or (not math.isnan(s) and abs(x - y) <= rel_sigma * s)
        if not ok:
            bad.append(f"{key[0]} {key[1]}: {x!r} vs {y!r} (relative {r:.3g})")
    for kind in sorted(worst):
        print(f"largest relative difference, {kind}: {worst[kind]:.3g}")
    for line in bad:
        print("DIFFERENT:", line)
    print(f"{len(a)} numbers compared, {len(bad)} outside the tolerance (relative {rel:g}; estimates {rel_sigma:g} sigma)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
