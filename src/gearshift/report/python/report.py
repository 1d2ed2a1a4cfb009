"""gearshift report: draws report-data.json into PNGs and one self-contained HTML page.

Usage: python3 report.py REPORT-DATA.json OUT_DIR

Run by `gearshift report` (app/report_command.cpp) from a temporary copy of
the scripts embedded in the binary. The page opens from disk with no server
and no network: the PNGs are embedded as data: URIs, the CSS is inline and
there are no scripts. Exit status 3: matplotlib or numpy cannot be imported.
"""

import base64
import html
import json
import math
import os
import sys

MISSING_MODULE_STATUS = 3

METRIC_ROWS = [
    # key, label, unit, scale, decimals
    ("engagements", "engagements", "", 1.0, 0),
    ("sync_peak_n", "sync peak", "N", 1.0, 1),
    ("sync_impulse_n_s", "sync impulse", "N s", 1.0, 3),
    ("second_bump_peak_n", "second bump", "N", 1.0, 1),
    ("second_bump_ratio", "second bump / sync peak", "", 1.0, 2),
    ("effort_j", "effort, push", "J", 1.0, 3),
    ("neutral_detent_peak_n", "neutral detent peak", "N", 1.0, 1),
    ("in_gear_detent_peak_n", "in-gear detent (pull-out)", "N", 1.0, 1),
    ("hysteresis_n", "hysteresis, free travel", "N", 1.0, 1),
    ("free_play_m", "free play in gear", "mm", 1e3, 2),
]

CROSSGATE_ROWS = [
    ("samples", "lane samples", "", 1.0, 0),
    ("peak_toward_positive_n", "peak toward +selection", "N", 1.0, 1),
    ("peak_toward_negative_n", "peak toward -selection", "N", 1.0, 1),
]

CSS = """
body { font-family: "DejaVu Sans", Helvetica, Arial, sans-serif; color: #1d2330; margin: 0;
       background: #f6f7f9; line-height: 1.45; font-size: 14px; }
main { max-width: 1180px; margin: 0 auto; padding: 18px 28px 40px; background: #fff; }
h1 { font-size: 24px; margin: 4px 0 2px; }
h2 { font-size: 18px; border-bottom: 2px solid #d8dde6; padding-bottom: 3px; margin-top: 34px; }
h3 { font-size: 15px; margin: 20px 0 6px; }
p.lead { color: #555f70; margin-top: 0; }
table { border-collapse: collapse; margin: 6px 0 14px; font-size: 13px; }
th, td { border: 1px solid #d8dde6; padding: 3px 9px; text-align: right; }
th { background: #eef1f6; font-weight: 600; }
td.name, th.name { text-align: left; }
table.metrics td.name { white-space: nowrap; }
table.inputs td { text-align: left; }
table.inputs th { text-align: left; width: 150px; }
td.bad { color: #b03a2e; font-weight: 600; }
td.good { color: #1e7b45; }
.figures { display: grid; grid-template-columns: repeat(auto-fill, minmax(520px, 1fr)); gap: 14px; }
figure { margin: 0; padding: 8px; border: 1px solid #e3e7ee; border-radius: 4px; background: #fff; }
figure img { width: 100%; height: auto; display: block; }
.figures.single { grid-template-columns: 1fr; }
figure.wide img { width: auto; max-width: 100%; margin: 0 auto; }
figure.wide figcaption { max-width: 960px; margin: 5px auto 0; }
figcaption { font-size: 12.5px; color: #444c5a; margin-top: 5px; }
ul.notes { background: #fff8e1; border: 1px solid #f0dca0; padding: 8px 8px 8px 28px; }
.metric-tables { display: grid; grid-template-columns: repeat(auto-fill, minmax(400px, 1fr));
                 gap: 0 22px; }
footer { margin-top: 36px; font-size: 12px; color: #6b7382; }
code { font-size: 12.5px; }
"""


def esc(value):
    return html.escape(str(value), quote=True)


def number(value, scale=1.0, decimals=1):
    if value is None or not isinstance(value, (int, float)) or not math.isfinite(value):
        return "&ndash;"
    return f"{value * scale:.{decimals}f}"


def sci(value):
    if value is None:
        return "&ndash;"
    return f"{value:+.2e}"


def png_dimensions(path):
    with open(path, "rb") as f:
        header = f.read(24)
    if header[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(f"{path} is not a PNG")
    return int.from_bytes(header[16:20], "big"), int.from_bytes(header[20:24], "big")


def figure_html(spec, out_dir, caption, wide=False):
    path = os.path.join(out_dir, spec["file"])
    with open(path, "rb") as f:
        encoded = base64.b64encode(f.read()).decode("ascii")
    width, height = png_dimensions(path)
    classes = "figure wide" if wide else "figure"
    return (
        f'<figure class="{classes}" data-kind="{esc(spec["kind"])}" data-file="{esc(spec["file"])}">'
        f'<a href="{esc(spec["file"])}"><img src="data:image/png;base64,{encoded}" '
        f'width="{width}" height="{height}" alt="{esc(spec["title"])}"></a>'
        f"<figcaption><b>{esc(spec['title'])}.</b> {caption} "
        f'<span class="file">(<code>{esc(spec["file"])}</code>)</span></figcaption></figure>'
    )


def inputs_table(data):
    rep = data["report"]
    inputs = data["inputs"]
    rows = [("generated", f"{esc(rep['generated_utc'])} (UTC)"),
            ("gearshift", esc(rep["gearshift_version"]))]
    log = inputs["log"]
    rows.append(("log", f"<code>{esc(log['path'])}</code>: {log['samples']} samples, "
                        f"{log['duration_s']:.2f} s at {log['rate_hz']:.0f} Hz"))
    rec = inputs.get("recording")
    if rec:
        meta = ", ".join(f"{esc(k)}: {esc(v)}" for k, v in rec["metadata"].items())
        rows.append(("recording", f"<code>{esc(rec['path'])}</code>: {rec['samples']} samples, "
                                  f"{rec['duration_s']:.2f} s at {rec['rate_hz']:.0f} Hz"
                                  + (f"<br><small>{meta}</small>" if meta else "")))
    else:
        rows.append(("recording", "none"))
    prof = inputs.get("profile")
    if prof:
        rows.append(("profile", f"{esc(prof['name'])} &mdash; {esc(prof['description'])} "
                                f"<small>(<code>{esc(prof['origin'])}</code>, from "
                                f"{esc(prof['source'])})</small>"))
    else:
        rows.append(("profile", "none"))
    dev = inputs["device"]
    rows.append(("device", f"{esc(dev['name'])} &mdash; {esc(dev['description'])}"))
    if rep.get("output_dir"):
        rows.append(("output", f"<code>{esc(rep['output_dir'])}</code>"))
    body = "".join(f"<tr><th>{k}</th><td>{v}</td></tr>" for k, v in rows)
    return f'<table class="inputs" id="inputs">{body}</table>'


def metric_table(title, rows, left, right, gear_name, table_class="metrics"):
    head = ("<tr><th class=\"name\">metric</th><th>log</th><th>recording</th>"
            "<th>log &minus; recording</th></tr>")
    body = []
    for key, label, unit, scale, decimals in rows:
        a = left.get(key) if left else None
        b = right.get(key) if right else None
        diff = a - b if (a is not None and b is not None) else None
        unit_text = f" [{unit}]" if unit else ""
        body.append(f"<tr><td class=\"name\">{esc(label)}{unit_text}</td>"
                    f"<td>{number(a, scale, decimals)}</td><td>{number(b, scale, decimals)}</td>"
                    f"<td>{number(diff, scale, decimals)}</td></tr>")
    return (f'<div><h3>{esc(title)}</h3><table class="{table_class}" data-gear="{esc(gear_name)}">'
            f"{head}{''.join(body)}</table></div>")


def gear_figures(data, out_dir, specs):
    out = ['<h2 id="gears">1. Force vs engagement position per gear</h2>']
    section = data.get("gears")
    if not section:
        out.append("<p>No gearbox profile: the per-gear figures are skipped (see the notes).</p>")
        return "".join(out)
    out.append(
        "<p class=\"lead\">The operator's force on the knob along the gear's coordinate "
        "s = direction &times; engagement (positive toward the gear), against s. Strokes come from "
        "the segmentation of each input by its own positions (docs/validation.md): the push runs "
        "from the neutral lane to the deepest point, the return from there back. Dark lines: "
        "push, light lines: return; blue solid: the log's load cell (the operator's force), blue "
        "dashed: what the device rendered (the commanded force, in the operator's sign); "
        "red/orange: the recording; thin "
        "grey: the profile's push (solid) and return (dashed) curves. The yellow band is the "
        "synchronizer window, the dotted line the engage threshold.</p>")
    gears = {g["gear"]: g for g in section["gears"]}
    items = []
    for spec in specs:
        g = gears[spec["gear"]]
        e = g["engagements"]
        cap = f"{e['log']} engagement(s) in the log"
        if e.get("recording") is not None:
            cap += f", {e['recording']} in the recording"
        items.append(figure_html(spec, out_dir, cap + "."))
    out.append(f'<div class="figures">{"".join(items)}</div>')
    if section["gears_not_reached"]:
        out.append("<p>Gears of the profile engaged in neither input: "
                   + ", ".join(esc(g) for g in section["gears_not_reached"]) + ".</p>")
    return "".join(out)


def pattern_html(data, out_dir, specs):
    out = ['<h2 id="pattern">2. Knob path over the shift pattern</h2>']
    grid = data["pattern"]["grid"]
    cap = ("Looking down on the knob: selection across, engagement along the gates. ")
    if grid:
        cap += (f"Walls from the profile's virtual grid: the neutral lane (half width "
                f"{grid['neutral_lane_half_width_m'] * 1e3:.1f} mm, shaded), the gates (half width "
                f"{grid['gate_half_width_m'] * 1e3:.1f} mm at the lane, narrowing to the gear's "
                f"backlash by the disengage threshold, closed by the end stop) and the lateral "
                f"stops at {grid['selection_min_m'] * 1e3:.0f} / "
                f"{grid['selection_max_m'] * 1e3:.0f} mm. Gear labels sit at the engaged "
                f"positions; dotted lines mark the planes.")
    paths = data["pattern"]["paths"]
    cap += f" The log's path has {paths['log']['samples']} samples"
    if paths.get("recording"):
        cap += f", the recording's {paths['recording']['samples']}"
    cap += "."
    out.append('<div class="figures single">' + "".join(figure_html(s, out_dir, esc(cap), wide=True)
                                                for s in specs) + "</div>")
    return "".join(out)


def time_html(data, out_dir, specs):
    out = ['<h2 id="time">3. Force and position over time</h2>']
    log = data["time"]["log"]
    items = []
    for spec in specs:
        if spec.get("source") == "recording":
            cap = ("The recording's knob position and the operator's force on both axes.")
        else:
            cap = ("Top: knob position. Middle and bottom: the force the device commands "
                   "(applied to the hand, after the stability layer, clamps and ramp) and the "
                   "operator's force on the knob (load cell) on the engagement and the selection "
                   "axis. At rest the two mirror each other. Green bands: the envelope's force "
                   "ramp; red: a latched fault.")
            if log["points"] < log["samples"]:
                cap += (f" Plotted {log['points']} of {log['samples']} samples (the minimum and "
                        f"maximum of every column per interval).")
        items.append(figure_html(spec, out_dir, esc(cap), wide=True))
    out.append('<div class="figures single">' + "".join(items) + "</div>")
    faults = log["faults"]
    if faults:
        rows = "".join(f"<tr><td>{f['time_s']:.3f}</td><td class=\"name\">{esc(f['cause'])}</td>"
                       f"<td>{f['code']}</td><td>{f['line']}</td></tr>" for f in faults)
        out.append('<h3>Faults</h3><table id="faults"><tr><th>time [s]</th><th class="name">cause'
                   '</th><th>code</th><th>log line</th></tr>' + rows + "</table>")
    else:
        out.append("<p>No fault latched in the log.</p>")
    flags = "".join(f"<tr><td class=\"name\">{esc(f['name'])}</td><td>{f['bit']}</td>"
                    f"<td>{f['cycles']}</td><td>{100.0 * f['cycles'] / max(1, log['samples']):.1f}"
                    f"</td></tr>" for f in log["flag_counts"])
    out.append('<h3>Flags</h3><table id="flags"><tr><th class="name">flag</th><th>bit</th>'
               '<th>cycles</th><th>% of cycles</th></tr>' + flags + "</table>")
    return "".join(out)


def stability_html(data, out_dir, specs):
    out = ['<h2 id="stability">4. Stability experiments</h2>']
    st = data.get("stability")
    if not st:
        out.append("<p>Not run (<code>--no-stability</code>).</p>")
        return "".join(out)
    comparison = st["comparison"]
    out.append(
        f"<p class=\"lead\">Run for this report on the simulated {esc(st['device'])} at "
        f"{st['rate_hz']:.0f} Hz (the log's device; b = {st['device_damping_n_s_per_m']:.3f} N s/m "
        f"at the knob, Colgate's 2b/T = {st['colgate_stiffness_n_per_m']:.0f} N/m) with the "
        f"simulated operator's <b>{esc(st['grip'])}</b> grip (docs/stability.md). Judged on the "
        f"plant's true position.</p>")
    for note in st.get("notes", []):
        out.append(f"<p>{esc(note)}</p>")
    out.append(
        f"<h3>The thesis's comparison on one wall contact</h3><p>A wall of "
        f"K = {comparison['stiffness_n_per_m']:.0f} N/m ({comparison['stiffness_factor']:g} "
        f"&times; 2b/T), B = {comparison['damping_n_s_per_m']:g} N s/m on the engagement axis: the "
        f"operator pushes {comparison['push_force_n']:g} N into it, holds "
        f"{comparison['hold_s']:g} s (half still, half dithered across a count) and releases. "
        f"Fixed damping: {comparison['fixed_damping_n_s_per_m']:g} N s/m; adaptive: identified on "
        f"a plain-coupling run of the same contact. {len(comparison['rows'])} wall runs, "
        f"{comparison['elapsed_s']:.1f} s.</p>")
    head = ("<tr><th class=\"name\">method</th><th class=\"name\">spec</th><th>stable</th>"
            "<th>energy generated [J]</th><th>one sample's work [J]</th>"
            "<th>hold back-and-forth [counts]</th><th>max force [N]</th>"
            "<th>release deficit [%]</th><th>press change [%]</th>"
            "<th>largest force step [% of peak]</th><th class=\"name\">fault</th></tr>")
    rows = []
    for r in comparison["rows"]:
        stable_class = "good" if r["stable"] else "bad"
        rows.append(
            f"<tr><td class=\"name\">{esc(r['label'])}</td><td class=\"name\"><code>"
            f"{esc(r.get('spec', r['method']))}</code></td><td class=\"{stable_class}\">"
            f"{'yes' if r['stable'] else 'no'}</td><td>{sci(r['energy_generated_j'])}</td>"
            f"<td>{r['one_sample_work_j']:.2e}</td><td>{r['hold_peak_to_peak_counts']:.1f}</td>"
            f"<td>{r['max_force_n']:.1f}</td><td>{100 * r['release_force_deficit']:.1f}</td>"
            f"<td>{100 * r['press_force_change']:.1f}</td>"
            f"<td>{100 * r['max_force_step_ratio']:.1f}</td>"
            f"<td class=\"name\">{esc(r['fault'])}</td></tr>")
    out.append(f'<table id="stability-comparison">{head}{"".join(rows)}</table>')
    # An identification that found no damping to add gives g0 = 0: the
    # adaptive method then renders as plain coupling, row for row.
    for r in comparison["rows"]:
        spec = r.get("spec", r["method"])
        if spec.startswith("adaptive:") and "g0=0" in spec.split(":", 1)[1].split(","):
            out.append(
                f'<p class="note" id="adaptive-note">Adaptive damping identified '
                f"<code>g0 = 0</code> on the plain-coupling run: the fit of force against "
                f"velocity found no damping to add, so the method renders as plain coupling and "
                f"its row is the same as <b>virtual coupling</b>'s. It adds damping on a contact "
                f"whose identification measures some (docs/stability.md).</p>")
            break
    z = st.get("zwidth")
    if not z:
        out.append("<p>Z-width not run (<code>--zwidth-dampings 0</code>).</p>")
        return "".join(out)
    damp = ", ".join(f"{d:.3g}" for d in z["dampings_n_s_per_m"])
    methods = ", ".join(m["method"] for m in z["methods"])
    out.append(
        f"<h3>Z-width</h3><p>The largest wall stiffness rendered stably, for each wall damping "
        f"B in {{{damp}}} N s/m ({len(z['dampings_n_s_per_m'])} values, 0 to "
        f"{z['max_damping_factor']:g} b, quadratically spaced) and each method ({methods}): "
        f"geometric bisection of closed-loop wall runs over "
        f"[{z['search_low_n_per_m']:g}, {z['search_high_n_per_m']:g}] N/m to "
        f"{100 * z['search_tolerance']:g} % ({z['runs']} wall runs, {z['elapsed_s']:.1f} s). "
        f"With a light grip stability is not monotone in K, so read the points as boundary "
        f"points. Next to them, the analytic lines and the port-energy test of an ideal position "
        f"source with no hand (no method, no delay; docs/stability.md), which reproduces them."
        "</p>")
    out.append('<div class="figures single">' + "".join(
        figure_html(s, out_dir, "Lines: closed-loop limits per method (a triangle: stable up to "
                    "the search ceiling). Dashed: Colgate's passivity line 2(b&minus;|B|)/T; "
                    "dash-dotted: the stability line 2(b+B)/T; open markers: the port-energy "
                    "boundary.", wide=True) for s in specs) + "</div>")
    head = "<tr><th>B [N s/m]</th>" + "".join(
        f"<th>{esc(m['method'])} [N/m]</th>" for m in z["methods"]) + (
        "<th>2(b&minus;|B|)/T [N/m]</th><th>2(b+B)/T [N/m]</th></tr>")
    rows = []
    for i, d in enumerate(z["dampings_n_s_per_m"]):
        cells = []
        for m in z["methods"]:
            if i < len(m["points"]):
                p = m["points"][i]
                mark = "" if p["bounded"] else " &ge;"
                cells.append(f"<td>{mark}{p['max_stable_stiffness_n_per_m']:.0f}</td>")
            else:
                cells.append("<td>&ndash;</td>")
        rows.append(f"<tr><td>{d:.3f}</td>{''.join(cells)}"
                    f"<td>{z['colgate_line'][i]['stiffness_n_per_m']:.0f}</td>"
                    f"<td>{z['stability_line'][i]['stiffness_n_per_m']:.0f}</td></tr>")
    out.append(f'<table id="zwidth-table">{head}{"".join(rows)}</table>')
    return "".join(out)


def metrics_html(data):
    out = ['<h2 id="metrics">5. Shift-quality metrics</h2>']
    section = data.get("gears")
    if not section:
        out.append("<p>No gearbox profile: no metrics (see the notes).</p>")
        return "".join(out)
    out.append(
        "<p class=\"lead\">Per gear, the mean over the gear's engagements that reached each phase "
        "(docs/validation.md, <code>compute_shift_quality</code>); &ndash;: not reached. Forces "
        "along +s; peaks from the &plusmn;5 ms smoothed force.</p>")
    tables = []
    for g in section["gears"]:
        tables.append(metric_table(f"Gear {g['gear']}", METRIC_ROWS, g["metrics"]["log"],
                                   g["metrics"]["recording"], g["gear"]))
    cross = section["crossgate"]
    tables.append(metric_table("Crossgate (neutral lane)", CROSSGATE_ROWS, cross["log"],
                               cross["recording"], "crossgate"))
    out.append(f'<div class="metric-tables">{"".join(tables)}</div>')
    with_rms = [g for g in section["gears"] if g.get("rms_difference")]
    if with_rms:
        bin_mm = with_rms[0]["rms_difference"]["bin_m"] * 1e3
        out.append(
            f"<h3>RMS difference of the force curves, log vs recording</h3><p>Per stroke, the mean "
            f"force of each input in {bin_mm:g} mm bins of s; the RMS of the differences over the "
            f"bins both fill, and as % of the recording's largest binned force. A shape measure "
            f"of two different runs, not the replay error of <code>gearshift validate</code>.</p>")
        head = ("<tr><th class=\"name\">gear</th><th>push [N]</th><th>return [N]</th>"
                "<th>all [N]</th><th>all [% of peak]</th><th>bins</th></tr>")
        rows = []
        for g in with_rms:
            d = g["rms_difference"]
            rows.append(f"<tr><td class=\"name\">{esc(g['gear'])}</td>"
                        f"<td>{number(d['push']['rms_n'], 1, 2)}</td>"
                        f"<td>{number(d['pull']['rms_n'], 1, 2)}</td>"
                        f"<td>{number(d['all']['rms_n'], 1, 2)}</td>"
                        f"<td>{number(d['all']['percent_of_peak'], 1, 1)}</td>"
                        f"<td>{d['all']['bins']}</td></tr>")
        out.append(f'<table id="rms-difference">{head}{"".join(rows)}</table>')
    return "".join(out)


CALIBRATION_CAPTIONS = {
    "calibration-torque": ("Torque coefficient",
                           "The joint torque each drive applies per N m commanded, from the "
                           "holding command with and without the mass; the error bars are one "
                           "standard error."),
    "calibration-gravity": ("Gravity",
                            "The mean of the forward and reverse commands over the joint angle, "
                            "less the fitted cogging, and the weight's torque of the fitted "
                            "mass times centre-of-mass distance."),
    "calibration-friction": ("Friction",
                             "Half the forward minus the reverse command at each speed, and the "
                             "fitted Coulomb plus viscous line."),
    "calibration-bode": ("Bode plot",
                         "The measured theta / tau at each tone (delay and hold included) and "
                         "the fitted J s^2 + b s + k through the device's delay and torque loop."),
    "calibration-ripple": ("Ripple and cogging",
                           "The identified cogging by rotor angle; the residual is the periodic "
                           "torque a check run with the map fed forward still found."),
}


def estimate_cell(e, decimals):
    return f"{e['value']:.{decimals}f} &plusmn; {e['uncertainty']:.2g}"


def calibration_html(data, out_dir):
    inputs = data["inputs"]["calibration"]
    cal = data["calibration"]
    rows = [("file", f"<code>{esc(inputs['path'])}</code>"),
            ("measured", f"{esc(inputs['date'])} by gearshift {esc(inputs['measured_by'])}"),
            ("device", f"{esc(inputs['device'])} &mdash; {esc(inputs['device_description'])}"),
            ("rate", f"{inputs['rate_hz']:g} Hz"),
            ("command", f"<code>{esc(inputs['command'])}</code>")]
    if inputs.get("plant"):
        rows.append(("simulated plant", esc(inputs["plant"])))
    parts = [
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">",
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">",
        f"<title>gearshift calibration: {esc(inputs['device'])}</title>",
        f"<style>{CSS}</style></head><body><main>",
        f"<h1>Calibration of {esc(inputs['device'])}</h1>",
        "<p class=\"lead\">What <code>gearshift calibrate</code> measured "
        "(docs/calibration.md); each figure with its standard uncertainty.</p>",
        '<table class="inputs" id="inputs">'
        + "".join(f"<tr><th>{k}</th><td>{v}</td></tr>" for k, v in rows) + "</table>",
    ]
    if data["notes"]:
        parts.append('<ul class="notes">' + "".join(f"<li>{esc(n)}</li>" for n in data["notes"])
                     + "</ul>")
    table = [("<tr><th class=\"name\">figure</th><th>selection</th><th>engagement</th></tr>")]

    def row(label, section, key, decimals):
        if section in cal:
            cells = "".join(f"<td>{estimate_cell(cal[section][a][key], decimals)}</td>"
                            for a in ("selection", "engagement"))
            table.append(f"<tr><td class=\"name\">{label}</td>{cells}</tr>")

    row("torque coefficient", "torque", "coefficient", 4)
    row("m d [kg m]", "gravity", "mass_times_com_kg_m", 5)
    row("Coulomb friction [N m]", "friction", "coulomb_nm", 4)
    row("viscous friction [N m s/rad]", "friction", "viscous_nm_s_per_rad", 5)
    row("inertia [kg m2]", "bode", "inertia_kg_m2", 5)
    row("damping [N m s/rad]", "bode", "damping_nm_s_per_rad", 5)
    row("stiffness [N m/rad]", "bode", "stiffness_nm_per_rad", 3)
    if "ripple" in cal:
        cells = "".join(f"<td>{cal['ripple'][a]['residual_fraction'] * 100:.2f} %</td>"
                        for a in ("selection", "engagement"))
        table.append(f"<tr><td class=\"name\">ripple residual</td>{cells}</tr>")
    parts.append("<h2>Figures</h2><table class=\"metrics\" id=\"calibration-figures\">"
                 + "".join(table) + "</table>")
    parts.append('<div class="figures">')
    for spec in data["figures"]:
        title, caption = CALIBRATION_CAPTIONS[spec["kind"]]
        parts.append(figure_html(dict(spec, title=title), out_dir, esc(caption)))
    parts.append("</div>")
    files = ", ".join(f"<code>{esc(s['file'])}</code>" for s in data["figures"])
    parts.append(
        f"<footer>Every figure is also a PNG in this directory: {files}; the data behind them is "
        f"<code>report-data.json</code>. Written by gearshift "
        f"{esc(data['report']['gearshift_version'])} (docs/report.md).</footer>")
    parts.append("</main></body></html>\n")
    return "".join(parts)


def render_html(data, out_dir):
    specs = {}
    for spec in data["figures"]:
        specs.setdefault(spec["kind"], []).append(spec)
    parts = [
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">",
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">",
        f"<title>gearshift report: {esc(os.path.basename(data['inputs']['log']['path']))}</title>",
        f"<style>{CSS}</style></head><body><main>",
        "<h1>gearshift report</h1>",
        f"<p class=\"lead\">Telemetry log <code>{esc(data['inputs']['log']['path'])}</code>"
        + (f" next to the recording <code>{esc(data['inputs']['recording']['path'])}</code>"
           if data["inputs"].get("recording") else "") + ".</p>",
        inputs_table(data),
    ]
    if data["notes"]:
        parts.append('<ul class="notes">' + "".join(f"<li>{esc(n)}</li>" for n in data["notes"])
                     + "</ul>")
    parts.append(gear_figures(data, out_dir, specs.get("gear-force", [])))
    parts.append(pattern_html(data, out_dir, specs.get("pattern", [])))
    parts.append(time_html(data, out_dir, specs.get("time", [])))
    parts.append(stability_html(data, out_dir, specs.get("zwidth", [])))
    parts.append(metrics_html(data))
    files = ", ".join(f"<code>{esc(s['file'])}</code>" for s in data["figures"])
    parts.append(
        f"<footer>Every figure is also a PNG ({150} dpi) in this directory: {files}; the data "
        f"behind them is <code>report-data.json</code>. Written by gearshift "
        f"{esc(data['report']['gearshift_version'])} (docs/report.md).</footer>")
    parts.append("</main></body></html>\n")
    return "".join(parts)


def main(argv):
    if len(argv) != 3:
        print("usage: report.py REPORT-DATA.json OUT_DIR", file=sys.stderr)
        return 2
    try:
        import matplotlib  # noqa: F401
        import numpy  # noqa: F401  (matplotlib needs it)
    except ImportError as error:
        print(f"matplotlib is not available ({error}); the report's figures need it "
              f"(Debian: apt install python3-matplotlib)", file=sys.stderr)
        return MISSING_MODULE_STATUS
    import figures

    with open(argv[1], encoding="utf-8") as f:
        data = json.load(f)
    out_dir = argv[2]
    figures.draw_all(data, out_dir)
    page = calibration_html(data, out_dir) if data.get("kind") == "calibration" else render_html(
        data, out_dir)
    with open(os.path.join(out_dir, "report.html"), "w", encoding="utf-8") as f:
        f.write(page)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
