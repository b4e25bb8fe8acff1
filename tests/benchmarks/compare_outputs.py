#!/usr/bin/python3
"""Compares two folders written by tests/benchmarks/design_outputs.sh (before / after a change).

Every JSON number and every CSV / YAML / text number must agree to a relative 1e-12 (or exactly);
strings must be equal except for paths to the folders themselves. Prints each difference and
exits 1 if there is one.
  tests/benchmarks/compare_outputs.py /tmp/before /tmp/after
  tests/benchmarks/compare_outputs.py --counts /tmp/before /tmp/after
--counts: the solver's work counts (JSON keys in COUNTS: Newton steps, convex solves) are listed
apart and may differ: a change that does less work to reach the same result changes them.
"""
import json
import math
import os
import re
import sys

REL = 1e-12
COUNTS = {"newton_steps", "convex_solves"}
ROOTS = []  # (folder a, folder b): their paths inside JSON strings are not differences
COUNT_LINES = []
ALLOW_COUNTS = False
NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def close(a, b):
    return a == b or abs(a - b) <= REL * max(abs(a), abs(b)) or (math.isnan(a) and math.isnan(b))


def compare_json(a, b, where, out):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{where}.{k}: only in one")
            elif ALLOW_COUNTS and k in COUNTS and a[k] != b[k]:
                COUNT_LINES.append(f"{where}.{k}: {a[k]!r} vs {b[k]!r} (work count)")
            else:
                compare_json(a[k], b[k], f"{where}.{k}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{where}: {len(a)} vs {len(b)} items")
        for i, (x, y) in enumerate(zip(a, b)):
            compare_json(x, y, f"{where}[{i}]", out)
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        if not close(float(a), float(b)):
            out.append(f"{where}: {a!r} vs {b!r}")
    elif isinstance(a, str) and isinstance(b, str) and ROOTS:
        if a.replace(ROOTS[0], "@") != b.replace(ROOTS[1], "@"):
            out.append(f"{where}: {a!r} vs {b!r}")
    elif a != b:
        out.append(f"{where}: {a!r} vs {b!r}")


COUNT_TEXT = re.compile(r"\b(\d+)( convex solves)")


def compare_text(a, b, where, out, root_a, root_b):
    la, lb = a.replace(root_a, "@").splitlines(), b.replace(root_b, "@").splitlines()
    if ALLOW_COUNTS:
        for i, (x, y) in enumerate(zip(la, lb)):
            cx, cy = COUNT_TEXT.findall(x), COUNT_TEXT.findall(y)
            if cx != cy:
                COUNT_LINES.append(f"{where}:{i + 1}: {cx} vs {cy} (work count)")
        la = [COUNT_TEXT.sub(r"#\2", x) for x in la]
        lb = [COUNT_TEXT.sub(r"#\2", y) for y in lb]
    if len(la) != len(lb):
        out.append(f"{where}: {len(la)} vs {len(lb)} lines")
    for i, (x, y) in enumerate(zip(la, lb)):
        if NUMBER.sub("#", x) != NUMBER.sub("#", y):
            out.append(f"{where}:{i + 1}: {x!r} vs {y!r}")
            continue
        for p, q in zip(NUMBER.findall(x), NUMBER.findall(y)):
            if not close(float(p), float(q)):
                out.append(f"{where}:{i + 1}: {p} vs {q}")


def main():
    global ALLOW_COUNTS
    args = sys.argv[1:]
    if args and args[0] == "--counts":
        ALLOW_COUNTS = True
        args = args[1:]
    root_a, root_b = args[0], args[1]
    ROOTS.extend([root_a, root_b])
    out = []
    names = sorted(set(os.listdir(root_a)) | set(os.listdir(root_b)))
    for name in names:
        pa, pb = os.path.join(root_a, name), os.path.join(root_b, name)
        if not (os.path.isfile(pa) and os.path.isfile(pb)):
            out.append(f"{name}: only in one folder")
            continue
        if name.endswith(".json"):
            compare_json(json.load(open(pa)), json.load(open(pb)), name, out)
        else:
            compare_text(open(pa).read(), open(pb).read(), name, out, root_a, root_b)
    for line in COUNT_LINES:
        print(line)
    for line in out[:50]:
        print(line)
    print(f"{len(names)} files compared, {len(out)} difference(s)")
    sys.exit(1 if out else 0)


main()
