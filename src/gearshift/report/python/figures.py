"""The figures of `gearshift report` (docs/report.md), drawn from report-data.json.

Everything is computed by the C++ side (src/gearshift/report/report_data.cpp); this module
only draws it with matplotlib's Agg backend into PNGs for papers: SI data,
plotted in mm and N with the units on every axis.
"""

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the backend is chosen)
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

DPI = 150

# One colour family per source, dark for the push stroke and light for the
# pull (return) stroke, so the two strokes read apart on noisy data where a
# dashed line would break up.
LOG_PUSH = "#1f4e99"
LOG_PULL = "#5dade2"
REC_PUSH = "#b03a2e"
REC_PULL = "#f0a35e"
PROFILE = "#6b6b6b"
WALL = "#222222"
LANE_FILL = "#eef2f7"
SYNC_FILL = "#fff1b8"
RAMP_FILL = "#d9f2d9"
FAULT_FILL = "#f9d6d5"
METHOD_COLOURS = ["#1f4e99", "#b03a2e", "#2e8b57", "#8e44ad", "#d35400", "#16a085"]

plt.rcParams.update(
    {
        "font.size": 9,
        "axes.titlesize": 10,
        "axes.labelsize": 9,
        "legend.fontsize": 8,
        "axes.grid": True,
        "grid.alpha": 0.3,
        "grid.linewidth": 0.6,
        "axes.spines.top": False,
        "axes.spines.right": False,
        "savefig.dpi": DPI,
        "figure.dpi": DPI,
    }
)


def mm(values):
    return [v * 1e3 for v in values]


def save(fig, out_dir, name):
    path = os.path.join(out_dir, name)
    fig.savefig(path, dpi=DPI, bbox_inches="tight", pad_inches=0.08)
    plt.close(fig)
    return path


def gear_force(spec, gear, out_dir):
    """Operator force along s vs s for one gear: log, recording, profile."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    w = gear["windows"]
    ax.axvspan(w["sync_window_from_m"] * 1e3, w["sync_window_to_m"] * 1e3, color=SYNC_FILL,
               zorder=0, lw=0)
    ax.axvline(w["engage_threshold_m"] * 1e3, color=PROFILE, lw=0.8, ls=":", zorder=1)
    ax.axhline(0.0, color="#999999", lw=0.6, zorder=1)
    curves = gear["profile_curves"]
    ax.plot(mm(curves["push"]["s_m"]), curves["push"]["force_n"], color=PROFILE, lw=0.8, zorder=2)
    ax.plot(mm(curves["pull"]["s_m"]), curves["pull"]["force_n"], color=PROFILE, lw=0.8, ls="--",
            zorder=2)
    recording = gear["series"].get("recording") or []
    for stroke in recording:
        colour = REC_PUSH if stroke["stroke"] == "push" else REC_PULL
        ax.plot(mm(stroke["s_m"]), stroke["force_n"], color=colour, lw=0.7, alpha=0.85, zorder=3)
    for stroke in gear["series"]["log"]:
        colour = LOG_PUSH if stroke["stroke"] == "push" else LOG_PULL
        ax.plot(mm(stroke["s_m"]), stroke["force_n"], color=colour, lw=1.1, zorder=4)
    rendered = gear["series"].get("log_rendered") or []
    for stroke in rendered:
        colour = LOG_PUSH if stroke["stroke"] == "push" else LOG_PULL
        ax.plot(mm(stroke["s_m"]), stroke["force_n"], color=colour, lw=0.9, ls=(0, (4, 2)),
                zorder=4)
    engagements = gear["engagements"]
    handles = [
        Line2D([], [], color=LOG_PUSH, lw=1.4, label="log, push (load cell)"),
        Line2D([], [], color=LOG_PULL, lw=1.4, label="log, return (load cell)"),
    ]
    if rendered:
        handles += [
            Line2D([], [], color=LOG_PUSH, lw=1.0, ls=(0, (4, 2)), label="log, push (rendered)"),
            Line2D([], [], color=LOG_PULL, lw=1.0, ls=(0, (4, 2)), label="log, return (rendered)"),
        ]
    if recording:
        handles += [
            Line2D([], [], color=REC_PUSH, lw=1.2, label="recording, push"),
            Line2D([], [], color=REC_PULL, lw=1.2, label="recording, return"),
        ]
    handles += [
        Line2D([], [], color=PROFILE, lw=0.8, label="profile, push"),
        Line2D([], [], color=PROFILE, lw=0.8, ls="--", label="profile, return"),
        Patch(color=SYNC_FILL, label="synchronizer window"),
        Line2D([], [], color=PROFILE, lw=0.8, ls=":", label="engage threshold"),
    ]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3,
              frameon=False, columnspacing=1.2, handlelength=1.8)
    ax.set_xlim(-1.0, w["end_stop_m"] * 1e3 + 4.0)
    ax.set_xlabel(f"position along the gate s [mm] (toward gear {gear['gear']})")
    ax.set_ylabel("operator force along s [N]")
    counts = f"log: {engagements['log']} engagement{'s' if engagements['log'] != 1 else ''}"
    if engagements.get("recording") is not None:
        n = engagements["recording"]
        counts += f", recording: {n} engagement{'s' if n != 1 else ''}"
    ax.set_title(f"Gear {gear['gear']} (plane {gear['plane']}) \u2014 {counts}")
    return save(fig, out_dir, spec["file"])


def pattern(spec, data, out_dir):
    """The knob path over the shift pattern, looking down on the knob."""
    section = data["pattern"]
    grid = section["grid"]
    paths = section["paths"]
    fig, ax = plt.subplots(figsize=(6.4, 6.4))
    handles = []
    if grid is not None:
        lane = grid["neutral_lane_half_width_m"] * 1e3
        x0 = grid["selection_min_m"] * 1e3
        x1 = grid["selection_max_m"] * 1e3
        ax.fill_between([x0, x1], [-lane, -lane], [lane, lane], color=LANE_FILL, lw=0, zorder=0)
        for plane in grid["planes"]:
            x = plane["selection_m"] * 1e3
            ax.plot([x, x], [-lane, lane], color="#9aa7b8", lw=0.6, ls=":", zorder=1)
            ax.text(x, -lane - 1.0, plane["name"], ha="center", va="top", fontsize=7,
                    color="#55606e")
        for wall in grid["walls"]:
            lw = 2.4 if wall["kind"] == "stop" else 1.1
            ax.plot(mm(wall["x_m"]), mm(wall["y_m"]), color=WALL, lw=lw, zorder=2,
                    solid_capstyle="butt")
        for gear in grid["gears"]:
            x = gear["selection_m"] * 1e3
            y = gear["engagement_m"] * 1e3
            ax.text(x, y, gear["gear"], ha="center", va="center", fontsize=9, fontweight="bold",
                    zorder=6, bbox={"boxstyle": "circle,pad=0.25", "fc": "white", "ec": WALL,
                                    "lw": 0.8, "alpha": 0.9})
        handles += [
            Line2D([], [], color=WALL, lw=1.1, label="gate and lane walls"),
            Line2D([], [], color=WALL, lw=2.4, label="lateral stops"),
            Patch(color=LANE_FILL, label="neutral lane"),
        ]
    recording = paths.get("recording")
    if recording is not None:
        ax.plot(mm(recording["selection_m"]), mm(recording["engagement_m"]), color=REC_PUSH,
                lw=0.6, alpha=0.55, zorder=3)
        handles.insert(0, Line2D([], [], color=REC_PUSH, lw=1.0, alpha=0.7, label="recording"))
    log = paths["log"]
    ax.plot(mm(log["selection_m"]), mm(log["engagement_m"]), color=LOG_PUSH, lw=0.9, zorder=4)
    handles.insert(0, Line2D([], [], color=LOG_PUSH, lw=1.2, label="log"))
    if grid is not None:
        reach = max(abs(g["end_stop_m"]) for g in grid["gears"]) * 1e3 if grid["gears"] else lane
        ax.set_xlim(grid["selection_min_m"] * 1e3 - 6.0, grid["selection_max_m"] * 1e3 + 6.0)
        ax.set_ylim(-reach - 6.0, reach + 6.0)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("selection [mm] (toward the higher gears' planes)")
    ax.set_ylabel("engagement [mm] (toward the odd gears)")
    title = "Knob path over the shift pattern"
    if grid is None:
        title += " (no profile: walls not drawn)"
    ax.set_title(title)
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=3,
              frameon=False)
    return save(fig, out_dir, spec["file"])


def _shade(axes, intervals, colour):
    for t0, t1 in intervals:
        for ax in axes:
            ax.axvspan(t0, t1, color=colour, lw=0, zorder=0)


def time_figure(spec, data, out_dir):
    """Position and force over time, of the log or of the recording."""
    source = spec.get("source", "log")
    series = data["time"][source]
    t = series["time_s"]
    if source == "log":
        fig, axes = plt.subplots(3, 1, figsize=(8.0, 6.6), sharex=True,
                                 gridspec_kw={"hspace": 0.12})
    else:
        fig, axes = plt.subplots(2, 1, figsize=(8.0, 4.8), sharex=True,
                                 gridspec_kw={"hspace": 0.12})
    ax_pos = axes[0]
    ax_pos.plot(t, mm(series["selection_m"]), color="#2e8b57", lw=0.9, label="selection")
    ax_pos.plot(t, mm(series["engagement_m"]), color="#8e44ad", lw=0.9, label="engagement")
    ax_pos.set_ylabel("knob position [mm]")
    outside = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "frameon": False}
    ax_pos.legend(**outside)
    extra = []
    if source == "log":
        ax_eng, ax_sel = axes[1], axes[2]
        ax_eng.plot(t, series["commanded_force_engagement_n"], color=LOG_PUSH, lw=0.8,
                    label="commanded\n(device on the hand)")
        ax_eng.plot(t, series["operator_force_engagement_n"], color=REC_PUSH, lw=0.8,
                    label="operator\n(hand on the knob)")
        ax_eng.set_ylabel("engagement force [N]")
        ax_sel.plot(t, series["commanded_force_selection_n"], color=LOG_PUSH, lw=0.8,
                    label="commanded\n(device on the hand)")
        ax_sel.plot(t, series["operator_force_selection_n"], color=REC_PUSH, lw=0.8,
                    label="operator\n(hand on the knob)")
        ax_sel.set_ylabel("selection force [N]")
        _shade(axes, series["ramp_intervals"], RAMP_FILL)
        _shade(axes, series["fault_intervals"], FAULT_FILL)
        if series["ramp_intervals"]:
            extra.append(Patch(color=RAMP_FILL, label="force ramp\n(soft start / stop)"))
        if series["fault_intervals"]:
            extra.append(Patch(color=FAULT_FILL, label="fault latched"))
        for fault in series["faults"]:
            for ax in axes:
                ax.axvline(fault["time_s"], color="#c0392b", lw=1.0, ls="--", zorder=5)
            ax_pos.annotate(f"fault: {fault['cause']}", xy=(fault["time_s"], 1.0),
                            xycoords=("data", "axes fraction"), xytext=(3, -10),
                            textcoords="offset points", fontsize=7, color="#c0392b",
                            bbox={"fc": "white", "ec": "none", "alpha": 0.85, "pad": 1.0})
        for ax in (ax_eng, ax_sel):
            ax.legend(**outside)
        if extra:
            handles, _ = ax_pos.get_legend_handles_labels()
            ax_pos.legend(handles=handles + extra, **outside)
        title = "Log: knob position and forces over time"
    else:
        ax_force = axes[1]
        ax_force.plot(t, series["operator_force_selection_n"], color="#2e8b57", lw=0.7,
                      label="selection")
        ax_force.plot(t, series["operator_force_engagement_n"], color="#8e44ad", lw=0.7,
                      label="engagement")
        ax_force.set_ylabel("operator force [N]")
        ax_force.legend(**outside)
        title = "Recording: knob position and operator force over time"
    axes[-1].set_xlabel("time [s]")
    axes[-1].set_xlim(t[0], t[-1])
    axes[0].set_title(title)
    fig.align_ylabels(axes)
    return save(fig, out_dir, spec["file"])


def zwidth(spec, data, out_dir):
    """Largest stable wall stiffness vs wall damping, with the analytic lines."""
    st = data["stability"]
    z = st["zwidth"]
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    dampings = z["dampings_n_s_per_m"]
    b = st["device_damping_n_s_per_m"]
    # Analytic lines on a fine grid of B.
    top = max(dampings) if dampings else b
    fine = [top * i / 200.0 for i in range(201)]
    rate = st["rate_hz"]
    colgate = [(B, 2.0 * (b - abs(B)) * rate) for B in fine if b - abs(B) > 0]
    if colgate:
        ax.plot([p[0] for p in colgate], [p[1] for p in colgate], color="black", lw=1.1, ls="--",
                label="Colgate: 2(b-|B|)/T (passive)")
    ax.plot(fine, [2.0 * (b + B) * rate for B in fine], color="#777777", lw=1.0, ls="-.",
            label="2(b+B)/T (stability line, Gil et al.)")
    markers = {"stability": ("o", "port energy, smooth sinusoids (stability)"),
               "passivity": ("s", "port energy, worst case (passivity)")}
    for entry in z["port_energy"]:
        marker, label = markers.get(entry["criterion"], ("o", entry["criterion"]))
        points = [p for p in entry["points"] if p["feasible"] and p["max_stiffness_n_per_m"] > 0]
        if points:
            ax.plot([p["damping_n_s_per_m"] for p in points],
                    [p["max_stiffness_n_per_m"] for p in points], ls="none", marker=marker,
                    mfc="none", mec="black", ms=6, label=label)
    for i, method in enumerate(z["methods"]):
        colour = METHOD_COLOURS[i % len(METHOD_COLOURS)]
        points = method["points"]
        if not points:
            continue
        xs = [p["damping_n_s_per_m"] for p in points]
        ys = [p["max_stable_stiffness_n_per_m"] for p in points]
        ax.plot(xs, ys, color=colour, lw=1.4, marker="o", ms=4.5,
                label=f"{method['method']}, closed loop ({st['grip']} grip)")
        unbounded = [p for p in points if not p["bounded"]]
        if unbounded:
            ax.plot([p["damping_n_s_per_m"] for p in unbounded],
                    [p["max_stable_stiffness_n_per_m"] for p in unbounded], ls="none",
                    marker="^", color=colour, ms=7)
    colgate_k = st["colgate_stiffness_n_per_m"]
    ax.axhline(colgate_k, color="black", lw=0.5, ls=":")
    ax.annotate(f"2b/T = {colgate_k:.0f} N/m", xy=(1.0, colgate_k),
                xycoords=("axes fraction", "data"), xytext=(-4, 3), textcoords="offset points",
                ha="right", fontsize=7)
    ax.set_yscale("log")
    # Colgate's line falls to 0 at B = b: the axis starts well below 2b/T
    # rather than following it down.
    highest = max([colgate_k * 10.0] + [p["max_stable_stiffness_n_per_m"]
                                        for m in z["methods"] for p in m["points"]])
    ax.set_ylim(colgate_k * 0.25, highest * 2.0)
    ax.set_xlabel("wall damping B [N s/m]")
    ax.set_ylabel("largest stable wall stiffness K [N/m]")
    ax.set_title(f"Z-width on {st['device']} at {rate:.0f} Hz (b = {b:.3f} N s/m at the knob)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, frameon=False)
    ax.set_xlim(-0.02 * max(top, 1e-9), top * 1.04 if top > 0 else 1.0)
    return save(fig, out_dir, spec["file"])


# ---- the calibration report (gearshift report --calibration) ----

AXES = ("selection", "engagement")
AXIS_COLOURS = {"selection": "#1f4e99", "engagement": "#b03a2e"}


def calibration_torque(spec, cal, out_dir):
    fig, ax = plt.subplots(figsize=(5.2, 3.0))
    values = [cal[a]["coefficient"]["value"] for a in AXES]
    errors = [cal[a]["coefficient"]["uncertainty"] for a in AXES]
    ax.bar(AXES, values, yerr=errors, capsize=4, color=[AXIS_COLOURS[a] for a in AXES])
    ax.axhline(1.0, color=WALL, lw=0.8, ls="--", label="the preset's torque constant")
    low = min(values + [1.0]) - 0.05
    ax.set_ylim(max(0.0, low), max(values + [1.0]) + 0.05)
    ax.set_ylabel("applied / commanded torque")
    ax.set_title(f"Torque coefficient ({cal['mass_kg'] * 1e3:.0f} g at the knob)")
    ax.legend(loc="lower right")
    return save(fig, out_dir, spec["file"])


def calibration_gravity(spec, cal, out_dir):
    fig, ax = plt.subplots(figsize=(6.0, 3.4))
    for a in AXES:
        c = AXIS_COLOURS[a]
        ax.plot(cal[a]["angle_rad"], cal[a]["holding_torque_nm"], ".", ms=3, color=c,
                label=f"{a}: holding torque (cogging taken out)")
        ax.plot(cal[a]["angle_rad"], cal[a]["fitted_torque_nm"], "-", lw=1.2, color=c,
                label=f"{a}: m d = {cal[a]['mass_times_com_kg_m']['value']:.5f} kg m")
    ax.set_xlabel("joint angle [rad]")
    ax.set_ylabel("torque [N m]")
    ax.set_title("Gravity: the torque that holds the lever")
    ax.legend(loc="best")
    return save(fig, out_dir, spec["file"])


def calibration_friction(spec, cal, out_dir):
    fig, ax = plt.subplots(figsize=(6.0, 3.4))
    speeds = cal["speeds_rad_s"]
    top = max(speeds) * 1.1
    for a in AXES:
        c = AXIS_COLOURS[a]
        fc = cal[a]["coulomb_nm"]["value"]
        b = cal[a]["viscous_nm_s_per_rad"]["value"]
        ax.plot(speeds, cal[a]["friction_nm"], "o", ms=4, color=c, label=f"{a}: measured")
        ax.plot([0.0, top], [fc, fc + b * top], "-", lw=1.0, color=c,
                label=f"{a}: {fc:.4f} N m + {b:.4f} N m s/rad x v")
    ax.set_xlim(0.0, top)
    ax.set_xlabel("joint speed [rad/s]")
    ax.set_ylabel("friction [N m]")
    ax.set_title("Friction: half the forward minus the reverse command")
    ax.legend(loc="best")
    return save(fig, out_dir, spec["file"])


def calibration_bode(spec, cal, out_dir):
    fig, (mag, phase) = plt.subplots(2, 1, figsize=(6.4, 5.2), sharex=True)
    for a in AXES:
        c = AXIS_COLOURS[a]
        f = cal[a]["frequency_hz"]
        mag.semilogx(f, cal[a]["magnitude_db"], "o", ms=4, color=c, label=f"{a}: measured")
        mag.semilogx(f, cal[a]["fitted_magnitude_db"], "-", lw=1.0, color=c,
                     label=f"{a}: J {cal[a]['inertia_kg_m2']['value']:.5f} kg m2, "
                           f"b {cal[a]['damping_nm_s_per_rad']['value']:.4f} N m s/rad")
        phase.semilogx(f, cal[a]["phase_deg"], "o", ms=4, color=c)
        phase.semilogx(f, cal[a]["fitted_phase_deg"], "-", lw=1.0, color=c)
    mag.set_ylabel("|theta / tau| [dB rad/(N m)]")
    mag.set_title(f"Frequency response (carrier {cal['carrier_speed_rad_s']:g} rad/s, "
                  f"delay {cal['delay_s'] * 1e3:.2f} ms)")
    mag.legend(loc="lower left")
    phase.set_ylabel("phase [deg]")
    phase.set_xlabel("frequency [Hz]")
    return save(fig, out_dir, spec["file"])


def calibration_ripple(spec, cal, out_dir):
    fig, ax = plt.subplots(figsize=(6.0, 3.4))
    for a in AXES:
        c = AXIS_COLOURS[a]
        ax.plot(cal[a]["rotor_angle_deg"], cal[a]["cogging_nm"], "-", lw=1.0, color=c,
                label=f"{a}: cogging {cal[a]['cogging_rms_nm']:.4f} N m rms, residual "
                      f"{cal[a]['residual_fraction'] * 100:.2f} %")
    ax.set_xlim(0, 360)
    ax.set_xlabel("rotor angle [deg]")
    ax.set_ylabel("cogging at the joint [N m]")
    ax.set_title("Ripple map: cogging over one rotor revolution")
    ax.legend(loc="best")
    return save(fig, out_dir, spec["file"])


CALIBRATION_FIGURES = {
    "calibration-torque": ("torque", calibration_torque),
    "calibration-gravity": ("gravity", calibration_gravity),
    "calibration-friction": ("friction", calibration_friction),
    "calibration-bode": ("bode", calibration_bode),
    "calibration-ripple": ("ripple", calibration_ripple),
}


def draw_all(data, out_dir):
    """Draws every figure data["figures"] lists; returns {file: path}."""
    gears = {}
    if data.get("gears"):
        gears = {g["gear"]: g for g in data["gears"]["gears"]}
    drawn = {}
    for spec in data["figures"]:
        kind = spec["kind"]
        if kind == "gear-force":
            drawn[spec["file"]] = gear_force(spec, gears[spec["gear"]], out_dir)
        elif kind == "pattern":
            drawn[spec["file"]] = pattern(spec, data, out_dir)
        elif kind == "time":
            drawn[spec["file"]] = time_figure(spec, data, out_dir)
        elif kind == "zwidth":
            drawn[spec["file"]] = zwidth(spec, data, out_dir)
        elif kind in CALIBRATION_FIGURES:
            section, draw = CALIBRATION_FIGURES[kind]
            drawn[spec["file"]] = draw(spec, data["calibration"][section], out_dir)
        else:
            raise ValueError(f"unknown figure kind {kind!r}")
    return drawn
