#!/usr/bin/python3
"""avs report: one self-contained HTML file (plots inline as PNG, no network) from the JSON and
CSV outputs of the avs commands. Uses matplotlib (Debian's python3-matplotlib), run with
/usr/bin/python3.

usage: avs_report.py --out report.html [--design design.json --design-csv design.csv]
                     [--optimize optimize.json] [--identify identify.json] [--check check.json]
                     [--as-built-design as-built-design.json --as-built-csv as-built-design.csv]
                     [--png-dir DIR]   (also write every plot as a PNG file, for looking at them)

Every section present in the inputs is drawn; a section whose input is missing says so.
"""
import argparse
import base64
import csv
import html
import io
import json
import math
import os
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

VERDICT_COLOURS = {"PASS": "#2e7d32", "FAIL": "#c62828", "UNDETERMINED": "#9e9e9e"}


class Report:
    def __init__(self, png_dir=None):
        self.parts = []
        self.png_dir = png_dir
        self.figures = 0

    def h2(self, text, anchor):
        self.parts.append(f'<h2 id="{anchor}">{html.escape(text)}</h2>')

    def p(self, text):
        self.parts.append(f"<p>{text}</p>")

    def table(self, header, rows):
        out = ["<table><tr>" + "".join(f"<th>{html.escape(str(h))}</th>" for h in header) + "</tr>"]
        for r in rows:
            out.append("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>")
        out.append("</table>")
        self.parts.append("\n".join(out))

    def figure(self, fig, name, caption):
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
        plt.close(fig)
        data = buf.getvalue()
        self.figures += 1
        if self.png_dir:
            os.makedirs(self.png_dir, exist_ok=True)
            with open(os.path.join(self.png_dir, f"{self.figures:02d}-{name}.png"), "wb") as f:
                f.write(data)
        b64 = base64.b64encode(data).decode("ascii")
        self.parts.append(
            f'<figure data-plot="{name}"><img alt="{html.escape(caption)}" src="data:image/png;base64,{b64}"/>'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>")

    def html(self, title):
        style = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}"
                 "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:3px 8px;"
                 "text-align:right}th{background:#f0f0f0}figure{margin:1em 0}img{max-width:100%}"
                 "figcaption{color:#555;font-size:90%}.missing{color:#a00}")
        return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
                f"<style>{style}</style></head><body><h1>{html.escape(title)}</h1>\n" + "\n".join(self.parts) +
                "\n</body></html>\n")


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def error_map(rows, plan, value_key, axes):
    """Pivot per-configuration rows of one plan into a 2-D array over the first two axes."""
    a0, a1 = axes[0], axes[1]
    sel = [r for r in rows if r["plan"] == plan]
    xs = sorted({float(r[a1]) for r in sel})
    ys = sorted({float(r[a0]) for r in sel})
    xi = {v: i for i, v in enumerate(xs)}
    yi = {v: i for i, v in enumerate(ys)}
    z = np.full((len(ys), len(xs)), np.nan)
    value = value_key if callable(value_key) else (lambda r: float(r[value_key]) if r[value_key] != "" else None)
    for r in sel:
        if r["status"] != "ok":
            continue
        v = value(r)
        if v is not None:
            z[yi[float(r[a0])], xi[float(r[a1])]] = v
    return np.array(xs), np.array(ys), z


def crop_to_data(ax, xs, ys, z):
    """Limit the axes to where the map has values (left-out configurations are blank)."""
    cols = np.where(np.isfinite(z).any(axis=0))[0]
    rows = np.where(np.isfinite(z).any(axis=1))[0]
    if len(cols) and len(rows):
        ax.set_xlim(xs[cols[0]], xs[cols[-1]])
        ax.set_ylim(ys[rows[0]], ys[rows[-1]])


def study_axes(rows):
    """The study's axis columns of a sweep CSV (e.g. tilt_deg, vergence_deg), in file order."""
    return [k for k in (rows[0].keys() if rows else [])
            if k not in ("plan", "configuration", "image_point", "status") and k.endswith(("_deg", "_rad", "_in", "_mm"))
            and not k.startswith(("p", "fixed", "worst", "rss", "mc_", "covariance", "range"))]


def missing(rep, what):
    rep.p(f'<span class="missing">{html.escape(what)}</span>')


def design_section(rep, design, rows):
    rep.h2("Design study: tolerance plans", "design")
    study = design["study"]
    rep.p(f"Head <b>{html.escape(design['head'])}</b>, model <b>{design['model']}</b>, headline mode "
          f"<b>{design['mode']}</b>; {study['kind']} of {study['configurations']} configurations; "
          f"{design['left_out']['evaluated']} evaluated, {design['left_out']['behind_camera']} left out behind a camera, "
          f"{design['left_out']['degenerate']} degenerate.")
    header = ["plan", "paper max rel. %", "worst %", "RSS %", "MC %", "relative cost", "description"]
    body = []
    for p in design["plans"]:
        m = p["modes"]
        fmt = lambda s: "-" if s is None else f"{s['max_relative_error_percent']:.2f}"
        body.append([p["name"], fmt(m["paper"]), fmt(m["worst"]), fmt(m["rss"]), fmt(m["monte_carlo"]),
                     f"{p['relative_cost']:.2f}", p.get("description", "")])
    rep.table(header, body)

    # Depth-error maps over the study's first two axes.
    axes_cols = study_axes(rows)
    if rows and len(axes_cols) >= 2:
        plans = [p["name"] for p in design["plans"]]
        n = len(plans)
        cols = min(3, n)
        rws = math.ceil(n / cols)
        fig, axs = plt.subplots(rws, cols, figsize=(4.4 * cols, 3.6 * rws), squeeze=False, layout="constrained")
        for k, plan in enumerate(plans):
            ax = axs[k // cols][k % cols]
            xs, ys, z = error_map(rows, plan, "fixed_rel", axes_cols)
            im = ax.pcolormesh(xs, ys, 100 * z, shading="nearest", cmap="viridis")
            crop_to_data(ax, xs, ys, z)
            ax.set_title(f"plan {plan}: |E|/|P| (%)")
            ax.set_xlabel(axes_cols[1].replace("_", " "))
            ax.set_ylabel(axes_cols[0].replace("_", " "))
            fig.colorbar(im, ax=ax)
        for k in range(n, rws * cols):
            axs[k // cols][k % cols].axis("off")
        fig.suptitle("Relative depth error, every tolerance at + sign (paper's mode)")
        rep.figure(fig, "error-maps", "Depth-error maps over the study's axes, one per plan (white: left out).")

    elif not rows:
        missing(rep, "no per-configuration CSV given (--design-csv): no error maps")


def sensitivity_section(rep, design):
    rep.h2("Sensitivity ranking", "sensitivity")
    sens = design["plans"][0]["sensitivity"]
    feats = [r["feature"] for r in sens["ranking"]]
    fig, ax = plt.subplots(figsize=(8, 0.35 * len(feats) + 1.2), layout="constrained")
    y = np.arange(len(feats))
    ax.barh(y - 0.2, [r["share_percent"] for r in sens["ranking"]], height=0.4, label="share of the peak")
    ax.barh(y + 0.2, [r["alone_percent"] for r in sens["ranking"]], height=0.4, label="alone (max over domain)")
    ax.set_yticks(y, feats)
    ax.invert_yaxis()
    ax.set_xlabel("percentage points of relative error")
    ax.legend()
    ax.set_title(f"Sensitivity of plan {design['plans'][0]['name']} (peak {sens['max_relative_error_percent']:.2f} %)")
    rep.figure(fig, "sensitivity", "Which tolerances matter: each feature's share of the peak error and its error alone.")


def label_points(fig, ax, points):
    """Annotates points so that no two labels overlap, nor a label a marker: each label takes the
    first free spot around its point (points close together, like Table 1's plans 1 to 4, get labels on different sides)."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    from matplotlib.transforms import Bbox
    taken = []  # display boxes of the labels placed and of every point's marker
    for _, x, y in points:
        px, py = ax.transData.transform((x, y))
        taken.append(Bbox([[px - 6, py - 6], [px + 6, py + 6]]))
    spots = [(6, 2), (-8, 2), (14, 12), (-14, 12), (14, -16), (-14, -16), (24, 24), (-24, 24), (24, -28),
             (-24, -28), (30, 0), (-30, 0)]
    for text, x, y in sorted(points, key=lambda t: -t[2]):
        for dx, dy in spots:
            a = ax.annotate(text, (x, y), textcoords="offset points", xytext=(dx, dy), fontsize=9,
                            ha="left" if dx > 0 else "right", va="center" if abs(dx) > 20 else "baseline",
                            arrowprops=None if abs(dx) < 10 else dict(arrowstyle="-", lw=0.6, color="0.4",
                                                                       shrinkA=1, shrinkB=3))
            box = a.get_window_extent(renderer).expanded(1.3, 1.3)
            if not any(box.overlaps(b) for b in taken):
                taken.append(box)
                break
            a.remove()
        else:
            ax.annotate(text, (x, y), textcoords="offset points", xytext=(6, 2), fontsize=9)


def cost_section(rep, design, optimize):
    rep.h2("Cost against accuracy", "cost")
    fig, ax = plt.subplots(figsize=(7, 4.5), layout="constrained")
    for p in design["plans"]:
        ax.scatter(p["relative_cost"], p["modes"]["paper"]["max_relative_error_percent"], color="#1565c0",
                   label="plans of --plans (labelled by name)" if p is design["plans"][0] else None)
    if optimize and optimize.get("curve"):
        pts = [(c["cost"], c["requirement_percent"]) for c in optimize["curve"] if c.get("feasible", True)]
        if pts:
            pts.sort()
            ax.plot([c for c, _ in pts], [r for _, r in pts], "-o", color="#ef6c00", label="optimal plans (curve)")
    if optimize and optimize.get("optimal"):
        o = optimize["optimal"]
        err = o["error"].get("verification_grid_exact_percent", optimize["requirement"]["relative_percent"])
        ax.scatter([o["cost"]], [err], marker="*", s=180, color="#ef6c00", edgecolor="k", zorder=5,
                   label=f"optimised plan ({o['cost']:.2f}, {err:.2f} %)")
    ax.legend(fontsize=9)
    ax.set_xlabel("relative manufacturing cost")
    ax.set_ylabel("max relative error, paper mode (%)")
    ax.set_title("Tolerance plans: cost against maximum error")
    ax.grid(alpha=0.3)
    label_points(fig, ax, [(p["name"], p["relative_cost"], p["modes"]["paper"]["max_relative_error_percent"])
                           for p in design["plans"]])
    rep.figure(fig, "cost-accuracy", "Every plan's cost against its maximum error"
               + (", with the optimised cost-accuracy curve." if optimize else "."))


def check_lines(identify, check):
    """Per link error: part, name, value, sigma, tolerance, verdict (internal units: rad, mm)."""
    if check and check.get("lines"):
        return [dict(l, determined=l["sigma"] is not None) for l in check["lines"]], check.get("k", 1.96)
    out = []
    for p in identify.get("parameters", []):
        if p.get("verdict"):  # link errors; mounts and target have no verdict
            out.append({"part": "", "parameter": p["name"], "value": p["value"] or 0.0, "sigma": p["sigma"],
                        "tolerance": p.get("tolerance"), "verdict": p["verdict"], "determined": p["determined"]})
    return out, 1.96


ANGULAR = ("dtheta", "dalpha")


def identification_section(rep, identify, check):
    rep.h2("Identified link errors against the tolerances", "identification")
    if not identify and not check:
        missing(rep, "no identification results given (--identify / --check)")
        return
    lines, k = check_lines(identify or {}, check)
    if identify:
        rep.p(f"{identify['frames']} frames, {identify['corners']} corners; reprojection RMS "
              f"{identify['rms_before_px']:.3f} &rarr; {identify['rms_after_px']:.3f} px; "
              f"{html.escape(identify.get('covariance_method', ''))}.")
    if check:
        counts = {v: sum(1 for l in lines if l["verdict"] == v) for v in VERDICT_COLOURS}
        rep.p(f"Check at confidence {check['confidence']} (k = {k:.2f}): "
              + ", ".join(f"{n} {v}" for v, n in counts.items()) + " parameters; parts: "
              + ", ".join(f"{html.escape(p)} <b>{v}</b>" for p, v in check.get("parts", {}).items()) + ".")
    groups = [("angles", "deg", [l for l in lines if l["parameter"].startswith(ANGULAR)], 180 / math.pi),
              ("lengths", "mm", [l for l in lines if not l["parameter"].startswith(ANGULAR)], 1.0)]
    groups = [g for g in groups if g[2]]
    fig, axs = plt.subplots(len(groups), 1, figsize=(10, 3.6 * len(groups)), squeeze=False, layout="constrained")
    for ax, (title, unit, ls, f) in zip(axs[:, 0], groups):
        x = np.arange(len(ls))
        for i, l in enumerate(ls):
            tol = (l["tolerance"] or 0) * f
            ax.add_patch(plt.Rectangle((i - 0.4, -tol), 0.8, 2 * tol, color="#bbdefb", zorder=0))
            c = VERDICT_COLOURS.get(l["verdict"], "k")
            if l["determined"]:
                ax.errorbar(i, l["value"] * f, yerr=k * l["sigma"] * f, fmt="o", color=c, capsize=4, zorder=3)
            else:
                ax.scatter(i, 0, marker="x", color=c, zorder=3)
        ax.set_xticks(x, [l["parameter"] + (f"\n{l['part']}" if l["part"] else "") for l in ls], fontsize=8)
        ax.set_xlim(-0.6, len(ls) - 0.4)
        ax.axhline(0, color="k", lw=0.5)
        ax.set_ylabel(f"link error ({unit})")
        ax.set_title(f"link errors: {title}")
        ax.grid(axis="y", alpha=0.3)
    handles = [plt.Line2D([], [], marker="o", ls="", color=c, label=v) for v, c in VERDICT_COLOURS.items()]
    handles += [plt.Line2D([], [], marker="x", ls="", color=VERDICT_COLOURS["UNDETERMINED"], label="not measurable"),
                plt.Rectangle((0, 0), 1, 1, color="#bbdefb", label="tolerance band (plan)")]
    axs[0, 0].legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1), fontsize=8)
    rep.figure(fig, "link-errors",
               f"Identified link errors with error bars of \u00b1k\u03c3 (k = {k:.2f}, the check's confidence) against "
               "each part's tolerance band, coloured by the check's verdict: PASS if |x| + k\u03c3 \u2264 tolerance, "
               "FAIL if |x| \u2212 k\u03c3 > tolerance, else UNDETERMINED. Crosses at 0: not measurable by this data "
               "(absorbed by a mount or the target pose).")


def residuals_section(rep, identify):
    rep.h2("Reprojection residuals", "residuals")
    if not identify or not identify.get("rms_per_frame"):
        missing(rep, "no identification results given (--identify)")
        return
    frames = identify["rms_per_frame"]
    before = np.array([f["before"] for f in frames])
    after = np.array([f["after"] for f in frames])
    fig, (ax, axc) = plt.subplots(1, 2, figsize=(11, 3.8), width_ratios=[4, 1], layout="constrained")
    x = np.arange(len(frames))
    ax.bar(x - 0.2, before, width=0.4, label="before (nominal head)", color="#ef9a9a")
    ax.bar(x + 0.2, after, width=0.4, label="after (identified)", color="#1565c0")
    ax.set_yscale("log")
    step = max(1, len(frames) // 15)
    ax.set_xticks(x[::step], [f["frame"] for f in frames][::step], rotation=45, fontsize=8)
    ax.set_xlim(-1, len(frames))
    ax.set_ylabel("RMS reprojection error (px, log)")
    ax.set_title("per frame")
    top = 4 * max(before.max(), max((c["before"] for c in identify.get("rms_per_camera", [])), default=0))
    ax.set_ylim(top=top)
    ax.legend(fontsize=8, loc="upper center", ncol=2)
    ax.grid(axis="y", alpha=0.3, which="both")
    cams = identify.get("rms_per_camera", [])
    xc = np.arange(len(cams))
    axc.bar(xc - 0.2, [c["before"] for c in cams], width=0.4, color="#ef9a9a")
    axc.bar(xc + 0.2, [c["after"] for c in cams], width=0.4, color="#1565c0")
    axc.set_xticks(xc, [c["camera"] for c in cams])
    axc.set_yscale("log")
    axc.set_ylim(ax.get_ylim())
    axc.set_title("per camera")
    axc.grid(axis="y", alpha=0.3, which="both")
    rep.figure(fig, "residuals-per-frame",
               f"RMS reprojection error per frame and per camera, before (nominal head) and after identification; "
               f"overall {identify['rms_before_px']:.3f} \u2192 {identify['rms_after_px']:.3f} px.")

    fig, axs = plt.subplots(1, 2, figsize=(10, 3.4), layout="constrained")
    for ax, v, name, c in ((axs[0], before, "before", "#ef9a9a"), (axs[1], after, "after", "#1565c0")):
        ax.hist(v, bins=min(20, max(5, len(v) // 3)), color=c, edgecolor="k", lw=0.5)
        ax.set_xlabel("per-frame RMS reprojection error (px)")
        ax.set_ylabel("frames")
        ax.set_title(f"{name} identification (median {np.median(v):.3f} px)")
    rep.figure(fig, "residuals-histogram",
               "Histogram of the per-frame RMS reprojection errors. identify.json holds no per-corner residuals "
               "(only the per-frame and per-camera RMS and the corners down-weighted by the robust loss), so the "
               "histogram is over frames, not corners.")
    dw = identify.get("down_weighted", [])
    if dw:
        rep.p(f"{len(dw)} corner(s) down-weighted by the robust loss (largest residual "
              f"{max(d['residual_px'] for d in dw):.2f} px).")


def as_built_section(rep, design_rows, ab_design, ab_rows):
    rep.h2("As designed, as built, compensated", "as-built")
    if not ab_rows:
        missing(rep, "no as-built sweep given (--as-built-csv, from `avs design --as_built`)")
        return
    if ab_design and ab_design.get("as_built"):
        a = ab_design["as_built"]
        rep.p(f"As built, nominal model (uncompensated): max relative error "
              f"{a['uncompensated']['max_relative_error_percent']:.2f} %; compensated (identified model, 1&sigma; "
              f"rms from the covariance): max {a['compensated_rms']['max_relative_error_percent']:.3f} %, "
              f"median {a['compensated_rms']['percentiles_relative_percent']['p50']:.3f} %; "
              f"{a.get('undetermined_parameters', 0)} undetermined parameter(s).")
    designed_plan = next((r["plan"] for r in ab_rows if r["plan"] not in ("as-built (uncompensated)",
                                                                           "compensated (1 sigma)")), None)
    base_rows = ab_rows if designed_plan else design_rows
    if not designed_plan and design_rows:
        designed_plan = "1" if any(r["plan"] == "1" for r in design_rows) else design_rows[0]["plan"]
    axes_cols = study_axes(ab_rows)
    if len(axes_cols) < 2:
        missing(rep, "the as-built sweep has fewer than two study axes: no maps")
        return
    rel = lambda r: float(r["fixed_rel"]) if r["fixed_rel"] != "" else None
    comp = lambda r: (float(r["covariance_rms_mm"]) / float(r["range_mm"])
                      if r["covariance_rms_mm"] != "" and float(r["range_mm"]) > 0 else None)
    maps = []
    if designed_plan:
        maps.append((f"as designed (plan {designed_plan}, + signs)", base_rows, designed_plan, rel))
    maps += [("as built, uncompensated", ab_rows, "as-built (uncompensated)", rel),
             ("compensated (1\u03c3 rms)", ab_rows, "compensated (1 sigma)", comp)]
    fig, axs = plt.subplots(1, len(maps), figsize=(4.6 * len(maps), 3.9), squeeze=False, layout="constrained")
    for ax, (title, rows, plan, value) in zip(axs[0], maps):
        xs, ys, z = error_map(rows, plan, value, axes_cols)
        z = 100 * z
        finite = z[np.isfinite(z)]
        vmax = float(finite.max()) if finite.size else 1.0
        if finite.size and vmax > 2 * np.percentile(finite, 95):  # a spike (parallel rays): clip it
            vmax = float(np.percentile(finite, 95))
        im = ax.pcolormesh(xs, ys, z, shading="nearest", cmap="viridis", vmin=0, vmax=vmax)
        crop_to_data(ax, xs, ys, z)
        peak = float(finite.max()) if finite.size else float("nan")
        ax.set_title(f"{title}\nmax {peak:.2f} %", fontsize=10)
        ax.set_xlabel(axes_cols[1].replace("_", " "))
        ax.set_ylabel(axes_cols[0].replace("_", " "))
        fig.colorbar(im, ax=ax, extend="max" if finite.size and peak > vmax else "neither", label="|E|/|P| (%)")
    rep.figure(fig, "as-built-maps",
               "Relative depth error over the study's axes: as designed (the plan's tolerances at + signs), the "
               "built head seen through the nominal model (uncompensated), and what remains after compensation with "
               "the identified model (1\u03c3 rms from its covariance). A map whose peak (near parallel "
               "rays) exceeds twice its 95th percentile has its colour scale clipped there (arrow on the colour bar; "
               "the peaks are given in the titles); white: left out.")


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--design")
    ap.add_argument("--design-csv")
    ap.add_argument("--optimize")
    ap.add_argument("--identify")
    ap.add_argument("--check")
    ap.add_argument("--as-built-design")
    ap.add_argument("--as-built-csv")
    ap.add_argument("--png-dir")
    ap.add_argument("--title", default="avs report")
    a = ap.parse_args(argv)

    def load(path):
        if not path:
            return None
        try:
            with open(path) as f:
                return json.load(f)
        except (OSError, ValueError) as e:
            sys.exit(f"avs report: {path}: cannot read JSON ({e})")

    design, optimize = load(a.design), load(a.optimize)
    identify, check, ab_design = load(a.identify), load(a.check), load(a.as_built_design)

    def rows_of(path):
        try:
            return read_csv(path) if path else []
        except OSError as e:
            sys.exit(f"avs report: {path}: cannot read CSV ({e})")

    rep = Report(a.png_dir)
    rows = rows_of(a.design_csv)
    if design:
        design_section(rep, design, rows)
        sensitivity_section(rep, design)
        cost_section(rep, design, optimize)
    else:
        for title, anchor in (("Design study", "design"), ("Sensitivity ranking", "sensitivity"),
                              ("Cost against accuracy", "cost")):
            rep.h2(title, anchor)
            missing(rep, "no design results given (--design)")
    identification_section(rep, identify, check)
    residuals_section(rep, identify)
    as_built_section(rep, rows, ab_design, rows_of(a.as_built_csv))
    out_dir = os.path.dirname(os.path.abspath(a.out))
    os.makedirs(out_dir, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out_dir, prefix=".report-")
    with os.fdopen(fd, "w") as f:
        f.write(rep.html(a.title))
    os.chmod(tmp, 0o644)
    os.replace(tmp, a.out)
    print(f"avs report: {rep.figures} plots written to {a.out}")


if __name__ == "__main__":
    main(sys.argv[1:])
