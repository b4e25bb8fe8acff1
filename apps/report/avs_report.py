#!/usr/bin/python3
"""avs report: one self-contained HTML file (plots inline as PNG, no network) from the JSON and
CSV outputs of the avs commands. Uses matplotlib (Debian's python3-matplotlib), run with
/usr/bin/python3.

usage: avs_report.py --out report.html [--design design.json --design-csv design.csv]
                     [--optimize optimize.json] [--identify identify.json] [--check check.json]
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
    for r in sel:
        if r["status"] != "ok" or r[value_key] == "":
            continue
        z[yi[float(r[a0])], xi[float(r[a1])]] = float(r[value_key])
    return np.array(xs), np.array(ys), z


def crop_to_data(ax, xs, ys, z):
    """Limit the axes to where the map has values (left-out configurations are blank)."""
    cols = np.where(np.isfinite(z).any(axis=0))[0]
    rows = np.where(np.isfinite(z).any(axis=1))[0]
    if len(cols) and len(rows):
        ax.set_xlim(xs[cols[0]], xs[cols[-1]])
        ax.set_ylim(ys[rows[0]], ys[rows[-1]])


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
    axes_cols = [k for k in (rows[0].keys() if rows else [])
                 if k not in ("plan", "configuration", "image_point", "status") and k.endswith(("_deg", "_rad", "_in", "_mm"))
                 and not k.startswith(("p", "fixed", "worst", "rss", "mc_", "covariance", "range"))]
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

    # Sensitivity bars of the first plan.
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


def cost_section(rep, design, optimize):
    rep.h2("Cost against accuracy", "cost")
    fig, ax = plt.subplots(figsize=(7, 4.5), layout="constrained")
    for p in design["plans"]:
        ax.scatter(p["relative_cost"], p["modes"]["paper"]["max_relative_error_percent"], color="#1565c0")
        ax.annotate(f"plan {p['name']}", (p["relative_cost"], p["modes"]["paper"]["max_relative_error_percent"]),
                    textcoords="offset points", xytext=(5, 3))
    if optimize and optimize.get("curve"):
        pts = [(c["cost"], c["requirement_percent"]) for c in optimize["curve"] if c.get("feasible", True)]
        if pts:
            pts.sort()
            ax.plot([c for c, _ in pts], [r for _, r in pts], "-o", color="#ef6c00", label="optimal plans (curve)")
            ax.legend()
    ax.set_xlabel("relative manufacturing cost")
    ax.set_ylabel("max relative error, paper mode (%)")
    ax.set_title("Tolerance plans: cost against maximum error")
    ax.grid(alpha=0.3)
    rep.figure(fig, "cost-accuracy", "Every plan's cost against its maximum error"
               + (", with the optimised cost-accuracy curve." if optimize else "."))


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--design")
    ap.add_argument("--design-csv")
    ap.add_argument("--optimize")
    ap.add_argument("--identify")
    ap.add_argument("--check")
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
    rep = Report(a.png_dir)
    if design:
        rows = read_csv(a.design_csv) if a.design_csv else []
        design_section(rep, design, rows)
        cost_section(rep, design, optimize)
    else:
        rep.h2("Design study", "design")
        rep.p('<span class="missing">no design results given</span>')
    out_dir = os.path.dirname(os.path.abspath(a.out))
    os.makedirs(out_dir, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out_dir, prefix=".report-")
    with os.fdopen(fd, "w") as f:
        f.write(rep.html(a.title))
    os.replace(tmp, a.out)
    print(f"avs report: {rep.figures} plots written to {a.out}")


if __name__ == "__main__":
    main(sys.argv[1:])
