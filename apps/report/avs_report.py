#!/usr/bin/python3
"""avs report: one self-contained HTML file (plots inline as PNG, no network) from the JSON and
CSV outputs of the avs commands, and the main job's summary. Run by `avs report` (apps/cmd_report.cc)
with /usr/bin/python3 and matplotlib (Debian's python3-matplotlib); this script is its
implementation and its options may change.

usage: avs_report.py [--out report.html] [--summary summary.json]
                     [--design design.json --design-csv design.csv] [--optimize optimize.json]
                     [--identify identify.json] [--check check.json]
                     [--as-built-design as-built-design.json --as-built-csv as-built-design.csv]
                     [--png-dir DIR]   (also write every plot as a PNG file, for looking at them)

Every section present in the inputs is drawn; a section whose input is missing says so. Each
JSON input carries "schema_version" (1 or 2 are read; a file without one is read as version 1,
with a warning). Fields the report does not use are ignored; a field it needs that is missing is
an error naming the file and the field. Exit status: 0, or 2 for bad input or a Python without
matplotlib.
"""
import argparse
import base64
import csv
import html
import io
import json
import math
import os
import re
import sys
import tempfile

SUPPORTED_SCHEMA_VERSIONS = (1, 2)
VERDICT_COLOURS = {"PASS": "#2e7d32", "FAIL": "#c62828", "UNDETERMINED": "#9e9e9e"}
LINK_ERROR_LABEL = re.compile(r"^(dtheta|dd|dr|dalpha)\[")  # model/head.h ErrorLabel
# The sweep CSV's per-configuration columns: plan, configuration, image_point, <one column per
# study axis, named <axis>_<unit>>, status, then the results.
CSV_LEADING = ("plan", "configuration", "image_point")
AS_BUILT_PLAN = "as-built (uncompensated)"
COMPENSATED_PLAN = "compensated (1 sigma)"
LENGTH_UNITS_MM = {"mm": 1.0, "cm": 10.0, "m": 1000.0, "in": 25.4, "ft": 304.8}
ANGULAR = ("dtheta", "dalpha")
CMAP = "turbo"  # many distinguishable hues: small differences stay visible on a scale of several decades
CONTOUR_LEVELS = [m * 10.0 ** e for e in range(-3, 5) for m in (1, 2, 5)]


class InputError(Exception):
    """Bad or incomplete input: reported as `avs report: <message>`, exit status 2."""


def import_plotting():
    """matplotlib and numpy, or a clear message (not a traceback) naming what is missing."""
    global plt, np, LogNorm
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt  # noqa: F811
        import numpy as np  # noqa: F811
        from matplotlib.colors import LogNorm  # noqa: F811
    except ImportError as e:
        sys.stderr.write(
            f"avs report: this Python ({sys.executable}) cannot import matplotlib/numpy ({e}).\n"
            "The report's plots need them: on Debian, `apt-get install python3-matplotlib` (apps/install-deps "
            "does it); or point AVS_PYTHON at a Python 3 that has matplotlib.\n")
        sys.exit(2)


# ---------------------------------------------------------------------------------------------
# Inputs


class Doc:
    """A JSON input: its path (for messages) and a strict accessor for the fields the report needs."""

    def __init__(self, path, data):
        self.path, self.data = path, data

    def need(self, *keys, obj=None, where=""):
        node = self.data if obj is None else obj
        trail = where
        for k in keys:
            trail += f"[{k}]" if isinstance(k, int) else (("." if trail else "") + k)
            try:
                node = node[k]
            except (KeyError, IndexError, TypeError):
                raise InputError(f"{self.path}: missing field '{trail}' (the report needs it; is this the "
                                 "right file, written by a matching avs?)") from None
        return node

    def get(self, *keys, default=None):
        """A field that may be absent: get("a", "b") is data["a"]["b"]; the default is by keyword only."""
        node = self.data
        for k in keys:
            try:
                node = node[k]
            except (KeyError, IndexError, TypeError):
                return default
        return node


def check_schema(path, data):
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a JSON object at the top level")
    v = data.get("schema_version")
    if v is None:
        sys.stderr.write(f"avs report: warning: {path} has no schema_version; read as version 1 "
                         "(written by an avs older than this report)\n")
        return 1
    if not isinstance(v, int) or isinstance(v, bool) or v not in SUPPORTED_SCHEMA_VERSIONS:
        raise InputError(f"{path}: schema_version {json.dumps(v)} is not supported: this report reads versions "
                         + " and ".join(map(str, SUPPORTED_SCHEMA_VERSIONS)) + " (is avs newer than its report?)")
    return v


def load_json(path):
    if not path:
        return None
    try:
        with open(path) as f:
            data = json.load(f)
    except (OSError, ValueError) as e:
        raise InputError(f"{path}: cannot read JSON ({e})") from None
    check_schema(path, data)
    return Doc(path, data)


def read_csv(path):
    if not path:
        return []
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        raise InputError(f"{path}: cannot read CSV ({e})") from None
    if rows:
        missing_cols = [c for c in CSV_LEADING + ("status",) if c not in rows[0]]
        if missing_cols:
            raise InputError(f"{path}: not a sweep CSV of `avs design --csv` (no column {', '.join(missing_cols)})")
    return rows


def study_axes(rows):
    """The study's axis columns of a sweep CSV (e.g. tilt_deg, vergence_deg, pan_deg): the columns
    between image_point and status, whatever their names."""
    if not rows:
        return []
    cols = list(rows[0].keys())
    return cols[cols.index("image_point") + 1:cols.index("status")]


def axis_label(col):
    name, _, unit = col.rpartition("_")
    return f"{name.replace('_', ' ')} ({unit})" if name else col


def length_unit(*docs):
    """The head file's length unit (name, millimetres per unit), from whichever input says it."""
    for d in docs:
        if d is None:
            continue
        for keys in (("units", "length"), ("study", "length_unit"), ("study", "image_point_unit")):
            name = d.get(*keys)
            if isinstance(name, str) and name in LENGTH_UNITS_MM:
                return name, LENGTH_UNITS_MM[name]
    return "mm", 1.0


# ---------------------------------------------------------------------------------------------
# Error maps


_MAPS = {}


def error_map(rows, plan, value, axes):
    """error_map_uncached, computed once per (rows, plan, value): the shared colour scale needs every
    map before the first is drawn."""
    key = (id(rows), plan, value, tuple(axes))
    if key not in _MAPS:
        _MAPS[key] = error_map_uncached(rows, plan, value, axes)
    return _MAPS[key]


def error_map_uncached(rows, plan, value, axes):
    """Pivot per-configuration rows of one plan into a 2-D array over the first two study axes.
    With more axes, each cell holds the MAXIMUM over the others (a map must never hide the worst
    case of an axis it does not show). value(row) -> float or None; rows not "ok" are left out."""
    a0, a1 = axes[0], axes[1]
    sel = [r for r in rows if r["plan"] == plan]
    xs = sorted({float(r[a1]) for r in sel})
    ys = sorted({float(r[a0]) for r in sel})
    xi = {v: i for i, v in enumerate(xs)}
    yi = {v: i for i, v in enumerate(ys)}
    z = np.full((len(ys), len(xs)), np.nan)
    for r in sel:
        if r["status"] != "ok":
            continue
        v = value(r)
        if v is None or not math.isfinite(v):
            continue
        i, j = yi[float(r[a0])], xi[float(r[a1])]
        if not (z[i, j] >= v):  # NaN or smaller: keep the maximum
            z[i, j] = v
    return np.array(xs), np.array(ys), z


def number(r, key):
    s = r.get(key, "")
    return float(s) if s not in ("", None) else None


def rel_of(key):
    """|E|/|P| in % from an absolute column (mm) and range_mm."""
    def f(r):
        e, p = number(r, key), number(r, "range_mm")
        return 100 * e / p if e is not None and p else None
    return f


def paper_rel(r):
    v = number(r, "fixed_rel")
    return 100 * v if v is not None else None


WORST_REL = rel_of("worst_abs_mm")
COMPENSATED_REL = rel_of("covariance_rms_mm")


def crop_to_data(ax, xs, ys, z):
    """Limit the axes to where the map has values (left-out configurations are blank)."""
    cols = np.where(np.isfinite(z).any(axis=0))[0]
    rows = np.where(np.isfinite(z).any(axis=1))[0]
    if len(cols) and len(rows):
        dx = (xs[1] - xs[0]) / 2 if len(xs) > 1 else 0.5
        dy = (ys[1] - ys[0]) / 2 if len(ys) > 1 else 0.5
        ax.set_xlim(xs[cols[0]] - dx, xs[cols[-1]] + dx)
        ax.set_ylim(ys[rows[0]] - dy, ys[rows[-1]] + dy)


def shared_norm(maps):
    """One logarithmic colour scale for every map of the report, so that colours compare across
    plans, modes and designed/built/compensated (a linear scale cannot show 0.2 % and 280 % at
    once). From the smallest positive value's 1st percentile to the largest value."""
    finite = np.concatenate([z[np.isfinite(z) & (z > 0)] for z in maps if z is not None] or [np.array([])])
    if finite.size == 0:
        return LogNorm(vmin=0.01, vmax=1)
    lo, hi = float(np.percentile(finite, 1)), float(finite.max())
    if hi <= lo:
        hi = lo * 10
    return LogNorm(vmin=lo, vmax=hi)


def draw_map(ax, xs, ys, z, norm, title, axes):
    """A map on the shared scale with its maximum marked (white star, value in the title)."""
    zp = np.where(z > 0, z, np.nan)
    im = ax.pcolormesh(xs, ys, zp, shading="nearest", cmap=CMAP, norm=norm)
    crop_to_data(ax, xs, ys, z)
    if np.isfinite(z).any():
        # Labelled contours on the 1-2-5 series: the shape of a map whose values span a small part
        # of the shared scale stays readable.
        # (none on a map with no positive value: zp is then all NaN, e.g. a map of zeros)
        positive = np.isfinite(zp).any()
        levels = [v for v in CONTOUR_LEVELS if positive and np.nanmin(zp) < v < np.nanmax(zp)]
        if levels and len(xs) > 1 and len(ys) > 1:
            with np.errstate(invalid="ignore"):
                cs = ax.contour(xs, ys, zp, levels=levels, colors="k", linewidths=0.5, alpha=0.7)
            ax.clabel(cs, fmt=lambda v: f"{v:g} %", fontsize=6, inline=True)
        i, j = np.unravel_index(np.nanargmax(z), z.shape)
        ax.plot(xs[j], ys[i], marker="*", ms=13, mfc="white", mec="black", mew=0.8, ls="", clip_on=False, zorder=5)
        ax.set_title(f"{title}\nmax {z[i, j]:.3g} % at {axes[1].rpartition('_')[0]} {xs[j]:g}, "
                     f"{axes[0].rpartition('_')[0]} {ys[i]:g}", fontsize=9)
    else:
        ax.set_title(f"{title}\n(nothing evaluated)", fontsize=9)
    ax.set_xlabel(axis_label(axes[1]), fontsize=8)
    ax.set_ylabel(axis_label(axes[0]), fontsize=8)
    ax.tick_params(labelsize=8)
    return im


def hidden_axes_note(axes):
    return (f" Each cell is the maximum over {', '.join(axis_label(a) for a in axes[2:])}, not shown."
            if len(axes) > 2 else "")


# ---------------------------------------------------------------------------------------------
# The summary: one place that states the main numbers, each with its mode (also written as
# summary.json by the main job).


def mode_max(design, plan, mode):
    m = design.need("modes", obj=plan, where=f"plans[{plan.get('name')}]").get(mode)
    return None if m is None else design.need("max_relative_error_percent", obj=m, where=f"modes.{mode}")


def is_link_error(p):
    """A parameter of identify.json that is a link error: by its "kind" (files before it: by the
    label, dtheta[...] dd[...] dr[...] dalpha[...]; mounts and targets carry verdicts too)."""
    kind = p.get("kind")
    return kind == "link_error" if kind is not None else bool(LINK_ERROR_LABEL.match(str(p.get("name", ""))))


def label(text):
    return f"{text:<20}"


def summarise(design, optimize, identify, check, ab):
    """The summary's numbers and lines: every figure names its mode; like is compared with like;
    an inconclusive check says so and why."""
    s, text = {}, []
    plan1 = None
    if design:
        plans = design.need("plans")
        plan1 = next((p for p in plans if p.get("name") == "1"), plans[0] if plans else None)
        if plan1 is None:
            raise InputError(f"{design.path}: no plans")
        paper, worst = mode_max(design, plan1, "paper"), mode_max(design, plan1, "worst")
        s["plan1"] = {"name": plan1["name"],
                      "max_relative_error_percent": design.need("max_relative_error_percent", obj=plan1),
                      "headline_mode": design.get("mode", default="paper"),
                      "paper_max_relative_error_percent": paper,
                      "worst_max_relative_error_percent": worst,
                      "relative_cost": design.need("relative_cost", obj=plan1)}
        text.append(label(f"plan {plan1['name']} (designed):")
                    + f"max |E|/|P| {paper:.2f} % paper mode (one head, every tolerance at +)"
                    + (f"; {worst:.2f} % worst mode (bound for any head within the tolerances)" if worst is not None
                       else "") + f"; cost {s['plan1']['relative_cost']:.2f}")
    if optimize:
        o = optimize.need("optimal")
        req = optimize.need("requirement")
        mode = req.get("mode", optimize.get("mode", default="paper"))
        err = optimize.need("error", "verification_grid_exact_percent", obj=o, where="optimal")
        s["optimal"] = {"cost": optimize.need("cost", obj=o, where="optimal"),
                        "max_relative_error_percent": err, "mode": mode,
                        "requirement_percent": optimize.need("relative_percent", obj=req, where="requirement"),
                        "verified": o.get("error", {}).get("verified")}
        src = f": plan {req['from_plan']}'s {mode}-mode max" if req.get("from_plan") else ""
        text.append(label("optimised plan:") + f"cost {s['optimal']['cost']:.2f}; max |E|/|P| {err:.2f} % {mode} mode, "
                    f"exact model (requirement {s['optimal']['requirement_percent']:.2f} %{src})"
                    + ("" if s["optimal"]["verified"] in (True, None) else "  ** NOT verified **"))
    if identify:
        params = identify.need("parameters")
        link = [p for p in params if is_link_error(p)]
        s["identify"] = {"rms_before_px": identify.need("rms_before_px"), "rms_after_px": identify.need("rms_after_px"),
                         "link_errors": len(link),
                         "link_errors_identified": sum(1 for p in link if p.get("determined")),
                         "link_errors_undetermined": sum(1 for p in link if not p.get("determined"))}
        i = s["identify"]
        text.append(label("identification:") + f"reprojection RMS {i['rms_before_px']:.3f} -> {i['rms_after_px']:.3f} px; "
                    f"{i['link_errors_identified']} of {i['link_errors']} link errors identified, "
                    f"{i['link_errors_undetermined']} not measurable from these images")
    if check:
        lines = check.need("lines")
        parts = check.need("parts")
        lc = {v: sum(1 for l in lines if l.get("verdict") == v) for v in VERDICT_COLOURS}
        pc = {v: sum(1 for p in parts.values() if p == v) for v in VERDICT_COLOURS}
        unmeasurable = sum(1 for l in lines if l.get("verdict") == "UNDETERMINED" and l.get("sigma") is None)
        too_uncertain = lc["UNDETERMINED"] - unmeasurable
        any_fail = bool(check.need("any_fail"))
        inconclusive = bool(parts) and pc["UNDETERMINED"] == len(parts)
        s["check"] = {"parameters": lc, "parts": pc, "any_fail": any_fail, "exit_status": 1 if any_fail else 0,
                      "confidence": check.get("confidence"), "inconclusive": inconclusive,
                      "undetermined_not_measurable": unmeasurable, "undetermined_too_uncertain": too_uncertain}
        trusted = check.get("trusted", default=True) is not False
        s["check"]["trusted"] = trusted
        verdict = ("** a part FAILs **" if any_fail else
                   "NO VERDICT: the identification's noise model cannot be trusted" if not trusted else
                   "INCONCLUSIVE, every part UNDETERMINED" if inconclusive
                   else "no part fails" + (f", {pc['UNDETERMINED']} part(s) UNDETERMINED" if pc["UNDETERMINED"] else ""))
        why = []
        if unmeasurable:
            why.append(f"{unmeasurable} not measurable from these images: they move like a camera mount or the target pose")
        if too_uncertain:
            k = check.get("k")
            why.append(f"{too_uncertain} measured, but ±kσ" + (f" (k = {k:.2f})" if isinstance(k, float) else "")
                       + " straddles the tolerance")
        if not trusted:
            why = []  # every verdict is UNDETERMINED for that one reason
        plan_name = check.get("plan") or (plan1["name"] if plan1 else None)
        conf = check.get("confidence")
        text.append(label(f"check (plan {plan_name}):" if plan_name else "check:") + f"{verdict}"
                    + (f" at {conf:g} confidence" if isinstance(conf, (int, float)) else "")
                    + f"; parts {pc['PASS']} PASS / {pc['FAIL']} FAIL / {pc['UNDETERMINED']} UNDETERMINED; "
                    f"link errors {lc['PASS']} PASS / {lc['FAIL']} FAIL / {lc['UNDETERMINED']} UNDETERMINED"
                    + (f" ({'; '.join(why)})" if why else ""))
    if ab:
        a = ab.need("as_built")
        unc = ab.need("uncompensated", "max_relative_error_percent", obj=a, where="as_built")
        comp = ab.need("compensated_rms", "max_relative_error_percent", obj=a, where="as_built")
        s["as_built"] = {"uncompensated_max_relative_error_percent": unc,
                         "compensated_max_relative_error_percent": comp,
                         "uncompensated_median_relative_error_percent":
                             a["uncompensated"].get("percentiles_relative_percent", {}).get("p50")}
        compare = ""
        if plan1 is not None and s["plan1"]["worst_max_relative_error_percent"] is not None:
            w = s["plan1"]["worst_max_relative_error_percent"]
            compare = (f": {'within' if unc <= w else 'ABOVE'} plan {plan1['name']}'s worst-mode bound {w:.2f} % "
                       "(the fair comparison: a built head's errors have their own signs; its camera mounts are "
                       "outside any plan)")
        text.append(label("as built:") + f"max |E|/|P| {unc:.2f} % uncompensated (built head, nominal model){compare}; "
                    f"{comp:.2f} % compensated (1σ rms of the identified model)")
    s["lines"] = text
    return s


def write_summary(path, s):
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=d, prefix=".summary-")
    with os.fdopen(fd, "w") as f:
        json.dump(s, f, indent=2)
        f.write("\n")
    os.chmod(tmp, 0o644)  # mkstemp creates 0600; every other output is 0644
    os.replace(tmp, path)


# ---------------------------------------------------------------------------------------------
# The HTML report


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
                 "figcaption{color:#555;font-size:90%}.missing{color:#a00}ul.summary li{margin:.3em 0}")
        return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
                f"<style>{style}</style></head><body><h1>{html.escape(title)}</h1>\n" + "\n".join(self.parts) +
                "\n</body></html>\n")


def missing(rep, what):
    rep.p(f'<span class="missing">{html.escape(what)}</span>')


def summary_section(rep, s):
    lines = [l for l in s["lines"] if not l.startswith("report:")]
    if not lines:
        return
    rep.h2("In brief", "summary")
    rep.parts.append('<ul class="summary">' + "".join(f"<li>{html.escape(l)}</li>" for l in lines) + "</ul>")
    rep.p("Modes: <b>paper</b>, one head with every tolerance at its + limit (the paper's Section 6); <b>worst</b>, "
          "the sign combination that maximises the error at each configuration (a bound for every head within the "
          "tolerances, first order); <b>RSS</b>, root-sum-square stack; <b>MC</b>, Monte Carlo percentile. "
          "|E|/|P|: depth error relative to the distance of the point.")


def fmt_mode(m):
    return "-" if m is None else f"{m['max_relative_error_percent']:.2f}"


def design_section(rep, design, rows, norm):
    rep.h2("Design study: tolerance plans", "design")
    study, left = design.need("study"), design.need("left_out")
    rep.p(f"Head <b>{html.escape(str(design.get('head', default='?')))}</b>, error model <b>{html.escape(str(design.get('model')))}"
          f"</b>; {html.escape(str(study.get('kind', 'study')))} of {study.get('configurations', '?')} configurations: "
          f"{left.get('evaluated', '?')} evaluated, {left.get('behind_camera', 0)} left out (the point behind a camera), "
          f"{left.get('degenerate', 0)} degenerate (parallel rays).")
    header = ["plan", "paper mode max %", "worst mode max %", "RSS max %", "Monte Carlo max %", "relative cost",
              "description"]
    body = []
    for k, p in enumerate(design.need("plans")):
        m = design.need("modes", obj=p, where=f"plans[{k}]")
        body.append([p.get("name", k), fmt_mode(m.get("paper")), fmt_mode(m.get("worst")), fmt_mode(m.get("rss")),
                     fmt_mode(m.get("monte_carlo")), f"{design.need('relative_cost', obj=p):.2f}",
                     p.get("description", "")])
    rep.table(header, body)

    axes = study_axes(rows)
    if not rows:
        missing(rep, "no per-configuration CSV given (design CSV): no error maps")
        return
    if len(axes) < 2:
        missing(rep, f"the study has {len(axes)} axis (axes); maps need two")
        return
    plans = [p["name"] for p in design.data["plans"]]
    modes = [("paper mode (every tolerance at +)", paper_rel), ("worst mode (worst signs per configuration)",
                                                               WORST_REL)]
    fig, axs = plt.subplots(len(plans), 2, figsize=(9.5, 2.7 * len(plans)), squeeze=False, layout="constrained")
    im = None
    for r, plan in enumerate(plans):
        for c, (mname, value) in enumerate(modes):
            xs, ys, z = error_map(rows, plan, value, axes)
            im = draw_map(axs[r][c], xs, ys, z, norm, f"plan {plan}, {mname}", axes)
    fig.colorbar(im, ax=axs, label="|E|/|P| (%, log scale, shared by every map in this report)", shrink=0.5,
                 location="right")
    rep.figure(fig, "error-maps",
               "Relative depth error over the study's axes, one row per plan: paper mode (left) beside worst mode "
               "(right), on one colour scale shared with the as-built maps below; the star marks each map's maximum; "
               "white: left out (point behind a camera, or parallel rays)." + hidden_axes_note(axes))


def sensitivity_section(rep, design):
    rep.h2("Sensitivity ranking", "sensitivity")
    plan = design.need("plans", 0)
    sens = design.need("sensitivity", obj=plan, where="plans[0]")
    ranking = design.need("ranking", obj=sens, where="plans[0].sensitivity")
    feats = [r["feature"] for r in ranking]
    fig, ax = plt.subplots(figsize=(8, 0.35 * len(feats) + 1.4), layout="constrained")
    y = np.arange(len(feats))
    ax.barh(y - 0.2, [r["share_percent"] for r in ranking], height=0.4, label="its share of the peak error")
    ax.barh(y + 0.2, [r["alone_percent"] for r in ranking], height=0.4,
            label="the error it causes alone (max over the study)")
    ax.set_yticks(y, [f"{r['feature']}  \u00b1{r['tolerance']:g} {r.get('tolerance_unit', '')}" for r in ranking],
                  fontsize=8)
    ax.invert_yaxis()
    ax.axvline(0, color="k", lw=0.5)
    ax.set_xlabel("percentage points of |E|/|P|, paper mode")
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title(f"Which tolerances of plan {plan.get('name')} matter (peak {sens['max_relative_error_percent']:.2f} %, "
                 "paper mode)", fontsize=10)
    ax.grid(axis="x", alpha=0.3)
    rep.figure(fig, "sensitivity", "Each tolerance's share of the peak error (negative: it reduces the peak) and the "
               "peak error it would cause alone.")


def label_points(fig, ax, points):
    """Annotates points so that no two labels overlap, nor a label a marker: each label takes the
    first free spot around its point (points close together, like Table 1's plans 1 to 4, get labels
    on different sides)."""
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
    mode = optimize.get("requirement", "mode", default="paper") if optimize else "paper"
    fig, ax = plt.subplots(figsize=(7, 4.5), layout="constrained")
    plans = design.need("plans")
    pts = []
    for p in plans:
        m = p["modes"].get(mode) or p["modes"]["paper"]
        pts.append((str(p["name"]), p["relative_cost"], m["max_relative_error_percent"]))
    ax.scatter([c for _, c, _ in pts], [e for _, _, e in pts], color="#1565c0", label="the given plans (by name)")
    if optimize and optimize.get("curve"):
        cpts = sorted((c["cost"], c["requirement_percent"]) for c in optimize.data["curve"] if c.get("feasible", True)
                      and "cost" in c)
        if cpts:
            ax.plot([c for c, _ in cpts], [r for _, r in cpts], "-o", color="#ef6c00", ms=4,
                    label="cheapest plan for each requirement")
    if optimize:
        o = optimize.need("optimal")
        err = optimize.need("error", "verification_grid_exact_percent", obj=o, where="optimal")
        ax.scatter([o["cost"]], [err], marker="*", s=180, color="#ef6c00", edgecolor="k", zorder=5,
                   label=f"optimised plan: cost {o['cost']:.2f}, {err:.2f} %")
        req = optimize.get("requirement", "relative_percent")
        if req:
            ax.axhline(req, color="#ef6c00", lw=0.8, ls="--", label=f"requirement {req:.2f} %")
    ax.legend(fontsize=8)
    ax.set_xlabel("relative manufacturing cost (eq. 40, Table 2)")
    ax.set_ylabel(f"max |E|/|P| over the study, {mode} mode (%)")
    ax.set_title("Tolerance plans: cost against maximum error")
    ax.grid(alpha=0.3)
    label_points(fig, ax, pts)
    rep.figure(fig, "cost-accuracy", f"Every plan's cost against its maximum error in {mode} mode"
               + (", with the cheapest plan for each requirement and the optimised plan." if optimize else "."))


def optimum_section(rep, optimize):
    rep.h2("The optimised plan's tolerances", "optimum")
    if not optimize:
        missing(rep, "no optimisation results given (optimize JSON)")
        return
    o = optimize.need("optimal")
    tol = optimize.need("tolerances", obj=o, where="optimal")
    e = o.get("error", {})
    rep.p(f"Cost <b>{o['cost']:.3f}</b> (global lower bound {o.get('lower_bound', float('nan')):.3f}); "
          f"max |E|/|P| {e.get('verification_grid_exact_percent', float('nan')):.3f} % on the study grid, exact model, "
          f"{html.escape(str(optimize.get('requirement', 'mode', default='paper')))} mode; "
          + ("<b>verified</b>." if e.get("verified") else "<b class='missing'>NOT verified</b>."))
    body = []
    for k, t in enumerate(tol):
        v = optimize.need("value", obj=t, where=f"optimal.tolerances[{k}]")
        body.append([t.get("variable", k), ", ".join(t.get("features", [])), f"\u00b1{v:.4g} {t.get('unit', '')}",
                     t.get("branch", ""), f"{t.get('cost', float('nan')):.3f}",
                     f"{t.get('lower', float('nan')):.4g} to {t.get('upper', float('nan')):.4g}"])
    rep.table(["tolerance", "features", "value", "grade", "cost", "allowed range"], body)


def check_lines(identify, check):
    """Per link error: part, name, value, sigma, tolerance, verdict (internal units: rad, mm)."""
    if check and check.get("lines"):
        return [dict(l, determined=l.get("sigma") is not None) for l in check.data["lines"]], check.get("k", default=1.96)
    out = []
    for p in (identify.get("parameters", default=[]) if identify else []):
        if is_link_error(p):
            out.append({"part": "", "parameter": p["name"], "value": p.get("value") or 0.0, "sigma": p.get("sigma"),
                        "tolerance": p.get("tolerance"), "verdict": p["verdict"], "determined": p.get("determined")})
    return out, 1.96


def identification_section(rep, identify, check, unit):
    rep.h2("Identified link errors against the tolerances", "identification")
    if not identify and not check:
        missing(rep, "no identification results given (identify / check JSON)")
        return
    lines, k = check_lines(identify, check)
    truth = {}
    if identify:
        for t in identify.get("truth_comparison", "lines", default=[]) or []:
            if "parameter" in t and t.get("truth") is not None:
                truth[t["parameter"]] = t["truth"]
        rep.p(f"{identify.need('frames')} frames, {identify.need('corners')} corners; reprojection RMS "
              f"{identify.need('rms_before_px'):.3f} &rarr; {identify.need('rms_after_px'):.3f} px; "
              f"{html.escape(identify.get('covariance_method', default=''))}.")
    if check:
        counts = {v: sum(1 for l in lines if l["verdict"] == v) for v in VERDICT_COLOURS}
        parts = check.need("parts")
        rep.p(f"Check at confidence {check.get('confidence')} (k = {k:.2f}): "
              + ", ".join(f"{n} {v}" for v, n in counts.items()) + " parameters; parts: "
              + ", ".join(f"{html.escape(p)} <b>{v}</b>" for p, v in parts.items()) + ".")
        details = check.get("part_details", default=None)
        if isinstance(details, list) and details:
            rep.table(["part", "verdict", "why"], [[d.get("part", ""), d.get("verdict", ""), d.get("reason", "")]
                                                   for d in details])
        if check.get("trusted", default=True) is False:
            rep.p("<b>No verdict</b>: the identification's noise model cannot be trusted ("
                  + html.escape(str(check.get("noise", default=""))) + "), so no part is declared PASS or FAIL.")
        elif parts and all(v == "UNDETERMINED" for v in parts.values()):
            rep.p("<b>The check is inconclusive</b>: no part can be declared PASS or FAIL. A part PASSes only when "
                  "every one of its link errors does and FAILs when one does; here none fails, and the others are "
                  "of two kinds. Link errors that move exactly like a camera mount or the target pose (crosses "
                  "below) cannot be measured from images of this kind at all: only knowing that mount or pose by "
                  "other means would separate them. Link errors measured with &plusmn;k&sigma; wider than the "
                  "tolerance need more, or better spread, joint positions.")
    unit_name, mm_per_unit = unit
    groups = [("angles", "deg", [l for l in lines if l["parameter"].startswith(ANGULAR)], 180 / math.pi),
              ("lengths", unit_name, [l for l in lines if not l["parameter"].startswith(ANGULAR)], 1 / mm_per_unit)]
    groups = [g for g in groups if g[2]]
    if not groups:
        missing(rep, "no link errors in the inputs")
        return
    fig, axs = plt.subplots(len(groups), 1, figsize=(10, 3.6 * len(groups)), squeeze=False, layout="constrained")
    for ax, (title, u, ls, f) in zip(axs[:, 0], groups):
        for i, l in enumerate(ls):
            tol = (l.get("tolerance") or 0) * f
            ax.add_patch(plt.Rectangle((i - 0.4, -tol), 0.8, 2 * tol, color="#bbdefb", zorder=0))
            c = VERDICT_COLOURS.get(l["verdict"], "k")
            if l["determined"]:
                ax.errorbar(i, (l.get("value") or 0) * f, yerr=k * l["sigma"] * f, fmt="o", color=c, capsize=4,
                            zorder=3)
            else:
                ax.scatter(i, 0, marker="x", color=c, zorder=3)
            if l["parameter"] in truth:
                ax.scatter(i + 0.18, truth[l["parameter"]] * f, marker="D", s=22, facecolor="none", edgecolor="k",
                           zorder=4)
        ax.set_xticks(np.arange(len(ls)), [l["parameter"] + (f"\n{l['part']}" if l.get("part") else "") for l in ls],
                      fontsize=8)
        ax.set_xlim(-0.6, len(ls) - 0.4)
        ax.axhline(0, color="k", lw=0.5)
        ax.set_ylabel(f"link error ({u})")
        ax.set_title(f"link errors: {title}")
        ax.grid(axis="y", alpha=0.3)
    handles = [plt.Line2D([], [], marker="o", ls="", color=c, label=f"{v} (\u00b1k\u03c3)") for v, c in
               VERDICT_COLOURS.items()]
    handles += [plt.Line2D([], [], marker="x", ls="", color=VERDICT_COLOURS["UNDETERMINED"],
                           label="not measurable from these images"),
                plt.Rectangle((0, 0), 1, 1, color="#bbdefb", label="the plan's tolerance band")]
    if truth:
        handles.append(plt.Line2D([], [], marker="D", ls="", mfc="none", mec="k", label="ground truth (simulation)"))
    axs[0, 0].legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1), fontsize=8)
    rep.figure(fig, "link-errors",
               f"Identified link errors with error bars of \u00b1k\u03c3 (k = {k:.2f}, the check's confidence) against "
               f"each part's tolerance band, lengths in {unit_name}, coloured by the check's verdict: PASS if "
               "|x| + k\u03c3 \u2264 tolerance, FAIL if |x| \u2212 k\u03c3 > tolerance, else UNDETERMINED. Crosses at "
               "0: not measurable by this data (absorbed by a mount or the target pose)."
               + (" Open diamonds: the simulation's true value." if truth else ""))


def residuals_section(rep, identify):
    rep.h2("Reprojection residuals", "residuals")
    if not identify or not identify.get("rms_per_frame"):
        missing(rep, "no identification results given (identify JSON)")
        return
    frames = identify.data["rms_per_frame"]
    before = np.array([f["before"] for f in frames])
    after = np.array([f["after"] for f in frames])
    cams = identify.get("rms_per_camera", default=[])
    fig, (ax, axc) = plt.subplots(1, 2, figsize=(11, 3.8), width_ratios=[4, 1], layout="constrained")
    x = np.arange(len(frames))
    ax.bar(x - 0.2, before, width=0.4, label="before (nominal head)", color="#ef9a9a")
    ax.bar(x + 0.2, after, width=0.4, label="after (identified head)", color="#1565c0")
    ax.set_yscale("log")
    step = max(1, len(frames) // 15)
    ax.set_xticks(x[::step], [f["frame"] for f in frames][::step], rotation=45, fontsize=8)
    ax.set_xlim(-1, len(frames))
    ax.set_ylabel("RMS reprojection error (px, log)")
    ax.set_title("per frame")
    top = 4 * max(before.max(), max((c["before"] for c in cams), default=0))
    ax.set_ylim(top=top)
    ax.legend(fontsize=8, loc="upper center", ncol=2)
    ax.grid(axis="y", alpha=0.3, which="both")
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
               f"overall {identify.data['rms_before_px']:.3f} \u2192 {identify.data['rms_after_px']:.3f} px.")

    corner_rows = identify.get("corner_residuals", "rows", default=None)
    if corner_rows:
        # |r| of every corner at the solution (identify.json "corner_residuals": reprojected - observed, px).
        cols = identify.data["corner_residuals"].get("columns", [])
        try:
            i_du, i_dv = cols.index("du_px"), cols.index("dv_px")
        except ValueError:
            raise InputError(f"{identify.path}: corner_residuals.columns must name du_px and dv_px")
        mag = np.hypot([r[i_du] for r in corner_rows], [r[i_dv] for r in corner_rows])
        fig, ax = plt.subplots(figsize=(7, 3.4), layout="constrained")
        ax.hist(mag, bins=40, color="#1565c0", edgecolor="k", lw=0.3)
        ax.set_yscale("log")
        ax.set_xlabel("|reprojected - observed| at the solution (px)")
        ax.set_ylabel("corners (log)")
        stats = (f"{len(mag)} corners: median {np.median(mag):.3f} px, "
                 f"95th percentile {np.percentile(mag, 95):.3f} px, max {mag.max():.3f} px")
        ax.set_title(stats)
        rep.figure(fig, "residuals-histogram",
                   f"Histogram of every corner's residual length after identification ({stats}; identify.json "
                   "corner_residuals). Corners down-weighted by the robust loss are the long tail.")
    else:
        fig, axs = plt.subplots(1, 2, figsize=(10, 3.4), layout="constrained")
        for ax, v, name, c in ((axs[0], before, "before", "#ef9a9a"), (axs[1], after, "after", "#1565c0")):
            ax.hist(v, bins=min(20, max(5, len(v) // 3)), color=c, edgecolor="k", lw=0.5)
            ax.set_xlabel("per-frame RMS reprojection error (px)")
            ax.set_ylabel("frames")
            ax.set_title(f"{name} identification (median {np.median(v):.3f} px)")
        rep.figure(fig, "residuals-histogram",
                   "Histogram of the per-frame RMS reprojection errors (this identify.json has no per-corner "
                   "residuals: it comes from an older avs), so the histogram is over frames, not corners.")
    coverage_figure(rep, identify)
    dw = identify.get("down_weighted", default=[])
    if dw:
        rep.p(f"{len(dw)} corner(s) down-weighted by the robust loss (largest residual "
              f"{max(d['residual_px'] for d in dw):.2f} px).")


def coverage_figure(rep, identify):
    """Where in each image the corners fell: identify.json "coverage" (a grid of cells per camera,
    counts row-major from the top-left). Empty cells are where distortion and the camera model are
    not constrained by this capture."""
    coverage = identify.get("coverage", default=None)
    if not coverage:
        return
    fig, axs = plt.subplots(1, len(coverage), figsize=(4.2 * len(coverage), 3.4), layout="constrained",
                            squeeze=False)
    notes = []
    for ax, c in zip(axs[0], coverage):
        rows, cols = c.get("rows"), c.get("cols")
        counts = c.get("counts")
        if not isinstance(rows, int) or not isinstance(cols, int) or not isinstance(counts, list) \
                or len(counts) != rows * cols or rows <= 0 or cols <= 0:
            raise InputError(f"{identify.path}: coverage of camera {c.get('camera')!r}: expected rows, cols "
                             f"and rows*cols counts")
        grid = np.array(counts, dtype=float).reshape(rows, cols)
        w, h = c.get("image_size", [cols, rows])
        masked = np.ma.masked_where(grid == 0, grid)
        cmap = plt.get_cmap("viridis").copy()
        cmap.set_bad("#eeeeee")
        im = ax.imshow(masked, cmap=cmap, extent=(0, w, h, 0), aspect="equal")
        for (i, j), n in np.ndenumerate(grid):
            ax.text((j + 0.5) * w / cols, (i + 0.5) * h / rows, f"{int(n)}", ha="center", va="center",
                    fontsize=7, color="k" if n == 0 else "w")
        ax.set_title(f"{c.get('camera')}: {int((grid > 0).sum())} of {rows * cols} cells")
        ax.set_xlabel("u (px)")
        ax.set_ylabel("v (px)")
        fig.colorbar(im, ax=ax, shrink=0.8, label="corners")
        if (grid == 0).any():
            notes.append(f"{c.get('camera')}: {int((grid == 0).sum())} empty")
    rep.figure(fig, "coverage",
               "Image coverage of the detected corners per camera (grey: no corner). "
               + ("Empty cells: " + ", ".join(notes) + "; distortion there is extrapolated." if notes
                  else "Every cell holds corners."))


def as_built_maps(design_rows, ab_rows):
    """The maps of the as-built section: (title, rows, plan, value) for designed (paper and worst),
    built and compensated, and the axes."""
    axes = study_axes(ab_rows)
    designed_plan = next((r["plan"] for r in ab_rows if r["plan"] not in (AS_BUILT_PLAN, COMPENSATED_PLAN)), None)
    base_rows = ab_rows if designed_plan else design_rows
    if not designed_plan and design_rows:
        designed_plan = "1" if any(r["plan"] == "1" for r in design_rows) else design_rows[0]["plan"]
    maps = []
    if designed_plan:
        maps.append((f"designed: plan {designed_plan}, paper mode", base_rows, designed_plan, paper_rel))
        maps.append((f"designed: plan {designed_plan}, worst mode", base_rows, designed_plan, WORST_REL))
    maps += [("as built, uncompensated", ab_rows, AS_BUILT_PLAN, paper_rel),
             ("compensated (1\u03c3 rms)", ab_rows, COMPENSATED_PLAN, COMPENSATED_REL)]
    return maps, axes


def as_built_section(rep, ab_design, maps, axes, norm):
    rep.h2("As designed, as built, compensated", "as-built")
    if not maps:
        missing(rep, "no as-built sweep given (as-built CSV, from `avs design --as_built`)")
        return
    if ab_design and ab_design.get("as_built"):
        a = ab_design.data["as_built"]
        rep.p(f"As built, seen through the nominal model (uncompensated): max |E|/|P| "
              f"{a['uncompensated']['max_relative_error_percent']:.2f} %, median "
              f"{a['uncompensated'].get('percentiles_relative_percent', {}).get('p50', float('nan')):.2f} %; "
              f"compensated (the identified model; 1&sigma; rms from its covariance): max "
              f"{a['compensated_rms']['max_relative_error_percent']:.3f} %, median "
              f"{a['compensated_rms'].get('percentiles_relative_percent', {}).get('p50', float('nan')):.3f} %; "
              f"{a.get('undetermined_parameters', 0)} undetermined parameter(s). The built head's errors have "
              "their own signs and include its camera mounts, which no plan tolerances: compare it with the worst "
              "mode (a bound), not with the paper mode (one particular head).")
    if len(axes) < 2:
        missing(rep, "the as-built sweep has fewer than two study axes: no maps")
        return
    cols = 2
    rws = math.ceil(len(maps) / cols)
    fig, axs = plt.subplots(rws, cols, figsize=(9.5, 3.3 * rws), squeeze=False, layout="constrained")
    im = None
    for k, (title, rows, plan, value) in enumerate(maps):
        xs, ys, z = error_map(rows, plan, value, axes)
        im = draw_map(axs[k // cols][k % cols], xs, ys, z, norm, title, axes)
    for k in range(len(maps), rws * cols):
        axs[k // cols][k % cols].axis("off")
    fig.colorbar(im, ax=axs, label="|E|/|P| (%, log scale, shared by every map in this report)", shrink=0.6)
    rep.figure(fig, "as-built-maps",
               "Relative depth error over the study's axes, on the report's shared colour scale: as designed (the "
               "plan's tolerances at + signs, and the worst signs), the built head seen through the nominal model "
               "(uncompensated), and what remains after compensation with the identified model (1\u03c3 rms from "
               "its covariance). The star marks each map's maximum; white: left out." + hidden_axes_note(axes))


def plan_capture_section(rep, plan):
    """Predicted sigma/tol per toleranced error of the planned capture beside avs simulate's
    farthest-point choice and a regular grid of the same size (`avs plan-capture --json`)."""
    if not plan:  # an optional section (the main job does not plan a capture): drawn only when given
        return
    rep.h2("Capture plan: predicted sigma / tolerance", "plan-capture")
    errors = [e for e in plan.need("errors") if e.get("sigma_over_tol") is not None]
    never = [e for e in plan.need("errors") if not e.get("measured") and e.get("tolerance")]
    limit = plan.need("decidable_below")
    rep.p(f"{html.escape(str(plan.need('frames')))} frames for {html.escape(str(plan.need('head')))}, plan "
          f"{html.escape(str(plan.need('plan')))}, placement {html.escape(str(plan.need('placement')))}: max sigma/tol "
          f"{plan.need('max_sigma_over_tol'):.3g} (no capture of as many of the candidates does better than "
          f"{plan.need('bound'):.3g}); avs simulate's farthest-point choice "
          f"{plan.need('farthest_point_max_sigma_over_tol'):.3g}, a regular grid {plan.need('grid_max_sigma_over_tol'):.3g}. "
          f"An error is decidable (a PASS is reachable) below sigma/tol = 1/k = {limit:.3g}.")
    if errors:
        fig, ax = plt.subplots(figsize=(max(6, 0.6 * len(errors) + 2), 3.8), layout="constrained")
        x = np.arange(len(errors))
        series = (("planned", "sigma_over_tol", "#1565c0"), ("farthest-point (avs simulate)", "farthest_sigma_over_tol", "#ef9a9a"),
                  ("regular grid", "grid_sigma_over_tol", "#bdbdbd"))
        for k, (name, key, colour) in enumerate(series):
            ax.bar(x + (k - 1) * 0.27, [e.get(key) or np.nan for e in errors], width=0.27, label=name, color=colour)
        ax.axhline(limit, color="#c62828", lw=1, ls="--", label=f"decidable below {limit:.3g}")
        ax.set_yscale("log")
        ax.set_xticks(x, [e["error"] for e in errors], rotation=45, fontsize=8)
        ax.set_ylabel("predicted sigma / tolerance (log)")
        ax.legend(fontsize=8)
        rep.figure(fig, "plan-capture", "predicted sigma/tol per toleranced error: planned capture, farthest-point "
                   "choice and regular grid of the same size")
        rep.table(["error", "planned", "farthest-point", "grid", "decidable"],
                  [[e["error"], f"{e['sigma_over_tol']:.3g}", f"{e.get('farthest_sigma_over_tol', float('nan')):.3g}",
                    f"{e.get('grid_sigma_over_tol', float('nan')):.3g}", "yes" if e.get("decidable") else "no"] for e in errors])
    if never:
        rep.p("Never decidable from this placement (no capture of it measures them on their own):")
        rep.table(["error", "why"], [[e["error"], e.get("weak", "")] for e in never])
    sm = plan.get("smallest")
    if sm and sm.get("possible"):
        rep.p(f"Smallest capture deciding every decidable error: {sm['frames']} frames (no capture of fewer than "
              f"{sm['lower_bound']} of the candidates can).")
    elif sm:
        rep.p(f"No capture from these candidates decides every measurable error: {html.escape(sm.get('why', ''))}")


def main(argv):
    ap = argparse.ArgumentParser(prog="avs report", description=__doc__.split("\n")[0])
    ap.add_argument("--out", help="the HTML report to write")
    ap.add_argument("--summary", help="write the summary as JSON here (and print it)")
    ap.add_argument("--design")
    ap.add_argument("--design-csv")
    ap.add_argument("--optimize")
    ap.add_argument("--identify")
    ap.add_argument("--check")
    ap.add_argument("--as-built-design")
    ap.add_argument("--as-built-csv")
    ap.add_argument("--plan-capture")
    ap.add_argument("--png-dir")
    ap.add_argument("--report-file", help="with --summary alone: the report the summary names")
    ap.add_argument("--title", default="avs report")
    a = ap.parse_args(argv)
    if not a.out and not a.summary:
        ap.error("give --out (the HTML report) or --summary (the summary JSON), or both")
    try:
        design, optimize = load_json(a.design), load_json(a.optimize)
        identify, check, ab_design = load_json(a.identify), load_json(a.check), load_json(a.as_built_design)
        plan_capture = load_json(a.plan_capture)
        s = summarise(design, optimize, identify, check, ab_design)
        report_path = a.out or a.report_file
        if report_path:
            s["report"] = report_path
            s["lines"].append(label("report:") + report_path)
        if a.summary:
            print("\n".join(s["lines"]))
            write_summary(a.summary, s)
        if not a.out:
            return 0
        import_plotting()
        rows, ab_rows = read_csv(a.design_csv), read_csv(a.as_built_csv)
        maps, ab_axes = as_built_maps(rows, ab_rows) if ab_rows else ([], [])
        # One colour scale for every map: the design maps (paper and worst, every plan) and the as-built ones.
        all_z = []
        d_axes = study_axes(rows)
        if design and len(d_axes) >= 2:
            for p in design.data.get("plans", []):
                for value in (paper_rel, WORST_REL):
                    all_z.append(error_map(rows, p["name"], value, d_axes)[2])
        if len(ab_axes) >= 2:
            for _, mrows, plan, value in maps:
                all_z.append(error_map(mrows, plan, value, ab_axes)[2])
        norm = shared_norm(all_z)

        rep = Report(a.png_dir)
        summary_section(rep, s)
        if design:
            design_section(rep, design, rows, norm)
            sensitivity_section(rep, design)
            cost_section(rep, design, optimize)
        else:
            for title, anchor in (("Design study", "design"), ("Sensitivity ranking", "sensitivity"),
                                  ("Cost against accuracy", "cost")):
                rep.h2(title, anchor)
                missing(rep, "no design results given (design JSON)")
        optimum_section(rep, optimize)
        identification_section(rep, identify, check, length_unit(design, ab_design, optimize))
        residuals_section(rep, identify)
        as_built_section(rep, ab_design, maps, ab_axes, norm)
        plan_capture_section(rep, plan_capture)
    except InputError as e:
        sys.stderr.write(f"avs report: {e}\n")
        return 2
    out_dir = os.path.dirname(os.path.abspath(a.out))
    os.makedirs(out_dir, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out_dir, prefix=".report-")
    with os.fdopen(fd, "w") as f:
        f.write(rep.html(a.title))
    os.chmod(tmp, 0o644)
    os.replace(tmp, a.out)
    print(f"avs report: {rep.figures} plots written to {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
