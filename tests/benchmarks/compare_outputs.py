#!/usr/bin/python3
"""Compares two folders written by tests/benchmarks/design_outputs.sh (before / after a change).

Every JSON number and every CSV / YAML / text number must agree to a relative 1e-12 (or exactly);
strings must be equal except for paths to the folders themselves. Prints each difference and
exits 1 if there is one.
  tests/benchmarks/compare_outputs.py /tmp/before /tmp/after
"""
import json
import math
import os
import re
import sys

REL = 1e-12
NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def close(a, b):
    return a == b or abs(a - b) <= REL * max(abs(a), abs(b)) or (math.isnan(a) and math.isnan(b))


def compare_json(a, b, where, out):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{where}.{k}: only in one")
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
    elif a != b:
        out.append(f"{where}: {a!r} vs {b!r}")


def compare_text(a, b, where, out, root_a, root_b):
    la, lb = a.replace(root_a, "@").splitlines(), b.replace(root_b, "@").splitlines()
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
    root_a, root_b = sys.argv[1], sys.argv[2]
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
    for line in out[:50]:
        print(line)
    print(f"{len(names)} files compared, {len(out)} difference(s)")
    sys.exit(1 if out else 0)


main()
