#!/usr/bin/python3
"""The paper's design sweep (Section 4, paper mode) in numpy: the fair baseline of issue 15.

What a competent numpy user writes from the paper alone: DH frames (eq. 1) for every configuration
at once, the least-squares point of eq. 36, the gradient dP/de by central finite differences of
the whole vectorised sweep (once per configuration, reused by every plan), and per plan the
first-order error E = G·t with every tolerance at its + sign (Section 6's mode). Prints per plan
the maximum relative error |E|/|P^N| over the configurations whose point is in front of both
cameras, as `avs design --mode paper --model first-order` does.

  /usr/bin/python3 tests/benchmarks/numpy_sweep.py datasets/heads/triclops.yaml datasets/plans/triclops-table1.yaml

Reads the head and plan files with PyYAML (Debian python3-yaml); handles revolute joints, one
image point and the study grid of the head file (what TRICLOPS uses), nothing else.
"""
import math
import sys

import numpy as np
import yaml

MM = {"mm": 1.0, "in": 25.4, "m": 1000.0, "cm": 10.0}


def angle_unit(units):
    return math.pi / 180 if units.get("angle", "deg") == "deg" else 1.0


def load(head_path, plans_path):
    h = yaml.safe_load(open(head_path))
    deg, mm = angle_unit(h["units"]), MM[h["units"]["length"]]
    joints = {j["name"]: i for i, j in enumerate(h["joints"])}
    limits = [(j["min"] * deg, j["max"] * deg) for j in h["joints"]]
    names = [l["name"] for l in h["links"]]
    links = []
    for l in h["links"]:
        parent = -1 if l["parent"] == "base" else names.index(str(l["parent"]))
        joint = -1 if l["joint"] == "none" else joints[l["joint"]]
        links.append((parent, joint, l["theta"] * deg, l["d"] * mm, l["r"] * mm, l["alpha"] * deg))
    cams = []
    for c in h["cameras"]:
        m = np.eye(4)
        m[:3, :3] = np.array(c["mount"]["rotation"]["matrix"], float)
        m[:3, 3] = np.array(c["mount"]["translation"], float) * mm
        cams.append((names.index(str(c["link"])), m, c["focal_length"] * mm))
    study = h["study"]
    uv = np.array(study["image_points"][0], float) * mm
    axes = []
    for a in study["axes"]:
        coeff = {joints[k]: v for k, v in a["joints"].items()}
        j0 = next(iter(coeff))
        lo = a.get("min", None)
        hi = a.get("max", None)
        if lo is None or hi is None:  # the joint limits of the axis' joint (coefficient ±1)
            l, u = limits[j0]
            l, u = (l, u) if coeff[j0] > 0 else (-u, -l)
            lo = l / deg if lo is None else lo
            hi = u / deg if hi is None else hi
        lo, hi, step = lo * deg, hi * deg, a["step"] * deg
        n = math.floor((hi - lo) / step + 1e-9)
        v = [lo + k * step for k in range(n + 1)]
        if hi - v[-1] > 1e-9 * max(1.0, abs(hi)):
            v.append(hi)
        axes.append((coeff, np.array(v)))
    base = np.zeros(len(joints))
    for k, v in study.get("fixed", {}).items():
        base[joints[k]] = v * deg
    p = yaml.safe_load(open(plans_path))
    pdeg, pmm = angle_unit(p["units"]), MM[p["units"]["length"]]
    part_links = {part["name"]: [names.index(str(l)) for l in part["links"]] for part in p["parts"]}
    plans = []
    for plan in p["plans"]:
        t = np.zeros(4 * len(links))
        for part, tol in plan["tolerances"].items():
            for link in part_links[part]:
                t[4 * link + 0] = tol["dtheta"] * pdeg
                t[4 * link + 1] = tol["dd"] * pmm
                t[4 * link + 2] = tol["dr"] * pmm
                t[4 * link + 3] = tol["dalpha"] * pdeg
        plans.append((str(plan["name"]), t))
    return links, cams, uv, axes, base, plans


def points(links, cams, uv, q, e):
    """Least-squares points (eq. 36) for joint arrays q (N × joints) and one error vector e."""
    n = q.shape[0]
    frames = []
    for i, (parent, joint, th0, d0, r0, al0) in enumerate(links):
        th = th0 + e[4 * i] + (q[:, joint] if joint >= 0 else 0.0)
        d, r, al = d0 + e[4 * i + 1], r0 + e[4 * i + 2], al0 + e[4 * i + 3]
        ct, st = np.cos(th) * np.ones(n), np.sin(th) * np.ones(n)
        ca, sa = math.cos(al), math.sin(al)
        a = np.zeros((n, 4, 4))
        a[:, 0, 0], a[:, 0, 1], a[:, 0, 2], a[:, 0, 3] = ct, -st * ca, st * sa, r * ct
        a[:, 1, 0], a[:, 1, 1], a[:, 1, 2], a[:, 1, 3] = st, ct * ca, -ct * sa, r * st
        a[:, 2, 1], a[:, 2, 2], a[:, 2, 3] = sa, ca, d
        a[:, 3, 3] = 1
        frames.append(a if parent < 0 else frames[parent] @ a)
    ata = np.zeros((n, 3, 3))
    atb = np.zeros((n, 3))
    views = []
    for link, mount, f in cams:
        pose = frames[link] @ mount
        rt = np.transpose(pose[:, :3, :3], (0, 2, 1))
        t = -np.einsum("nij,nj->ni", rt, pose[:, :3, 3])
        l = np.array([[f, 0, -uv[0]], [0, f, -uv[1]]])
        a = np.einsum("ij,njk->nik", l, rt)
        b = -np.einsum("ij,nj->ni", l, t)
        ata += np.einsum("nji,njk->nik", a, a)
        atb += np.einsum("nji,nj->ni", a, b)
        views.append((rt, t))
    # Parallel rays (vergence 0 on TRICLOPS) leave AᵀA singular: those are left out, as in avs.
    size = np.linalg.norm(ata, axis=(1, 2))
    ok = np.abs(np.linalg.det(ata)) > 1e-12 * size**3
    ata[~ok] = np.eye(3)
    p = np.linalg.solve(ata, atb[:, :, None])[:, :, 0]
    front = ok.copy()
    for rt, t in views:
        front &= np.einsum("ni,ni->n", rt[:, 2, :], p) + t[:, 2] > 0
    return p, front


def main():
    links, cams, uv, axes, base, plans = load(sys.argv[1], sys.argv[2])
    grids = np.meshgrid(*[v for _, v in axes], indexing="ij")  # last axis fastest, as avs
    q = np.tile(base, (grids[0].size, 1))
    for (coeff, _), g in zip(axes, grids):
        for j, c in coeff.items():
            q[:, j] += c * g.ravel()
    ne = 4 * len(links)
    zero = np.zeros(ne)
    p0, front = points(links, cams, uv, q, zero)
    h = 1e-6
    grad = np.zeros((q.shape[0], 3, ne))
    for k in range(ne):
        ep, em = zero.copy(), zero.copy()
        ep[k], em[k] = h, -h
        grad[:, :, k] = (points(links, cams, uv, q, ep)[0] - points(links, cams, uv, q, em)[0]) / (2 * h)
    rng = np.linalg.norm(p0, axis=1)
    print(f"numpy sweep: {q.shape[0]} configurations, {int(front.sum())} evaluated")
    for name, t in plans:
        e = grad @ t
        rel = np.linalg.norm(e, axis=1)[front] / rng[front]
        print(f"plan {name}: paper max relative error {100 * rel.max():.4f} %")


main()
