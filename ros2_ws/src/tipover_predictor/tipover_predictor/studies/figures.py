"""The report's figures, drawn only from its CSV files (what is plotted is what is shipped).

One module for all of them, though over 400 lines: the figures share their style, the
tip-over threshold line and the map axes, and each is a few dozen lines that only the report
calls.

Each ``figure_*`` function takes the table(s) read by :func:`tables.read_csv` and returns a
matplotlib :class:`~matplotlib.figure.Figure` (object API, no pyplot, no display needed).
Conventions: forward rotation of the base (``-q3``, nose down) is positive and in degrees;
the red dotted line is always the tip-over threshold — the static point of no return, where the
total mass centre is over the front edge B (:func:`tipover_core.capacity.tip_angle`), or on
the load charts the static tipping load.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from tipover_predictor.studies.cases import DUMP_TIMES
from tipover_predictor.studies.paper import K_NOMINAL, limit_name, sci
from tipover_predictor.studies.tables import select

THRESHOLD = {"color": "tab:red", "linestyle": ":", "linewidth": 1.8}
"""Line style of the tip-over threshold in every figure."""

RIGID = {"color": "black", "linestyle": "--", "linewidth": 1.4}
"""Line style of the rigid-contact model."""

DPI = 130
POINTS = ("rear_edge", "front_edge", "boom_foot", "boom_tip", "grapple")


def _fig(width: float, height: float) -> Figure:
    return Figure(figsize=(width, height), layout="constrained", dpi=DPI)


def _style(ax: Axes) -> None:
    ax.grid(True, alpha=0.3)
    ax.tick_params(labelsize=9)


def save(fig: Figure, path: str | Path) -> Path:
    """Write ``fig`` as PNG."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    return path


def _moving_spans(
    t: np.ndarray, *angles: np.ndarray, rate: float = 2.0, shortest: float = 0.3
) -> list[tuple[float, float]]:
    """Intervals longer than ``shortest`` [s] where a joint moves faster than ``rate`` [deg/s]."""
    moving = np.zeros(t.size, dtype=bool)
    for a in angles:
        moving |= np.abs(np.gradient(a, t)) > rate
    return [(a, b) for a, b in _runs(t, moving) if b - a >= shortest]


# ---------------------------------------------------------------------------- Figure 5
def _sketch(ax: Axes, row: Mapping[str, float], x0: float) -> None:
    p = {n: np.array([row[f"{n}_x_m"], row[f"{n}_y_m"]]) for n in POINTS}
    a, b = p["rear_edge"], p["front_edge"]
    u = (b - a) / np.linalg.norm(b - a)
    nrm = np.array([-u[1], u[0]])
    h = float((p["boom_foot"] - a) @ nrm)
    ax.axhline(0.0, color="saddlebrown", linewidth=2)
    ax.add_patch(
        Polygon(
            [a, b, b + h * nrm, a + h * nrm], closed=True, facecolor="khaki", edgecolor="dimgray"
        )
    )
    for edge in (a, b):
        if edge[1] <= x0:  # the spring is in contact
            ax.plot([edge[0], edge[0]], [0.0, edge[1]], color="dimgray", linewidth=2.5)
    ax.plot(*np.array([p["boom_foot"], p["boom_tip"]]).T, color="tab:orange", linewidth=3)
    ax.plot(*np.array([p["boom_tip"], p["grapple"]]).T, color="tab:blue", linewidth=3)
    ax.plot(*p["grapple"], "o", color="sienna", markersize=9)
    ax.set_xlim(-1.0, 12.0)
    ax.set_ylim(-0.8, 7.0)
    ax.set_aspect("equal")
    ax.tick_params(labelsize=8)


def figure_link_motions(table: Mapping[str, Any], pose_times: Sequence[float], x0: float) -> Figure:
    """Figure 5: boom and stick angles over time, and sketches of the machine."""
    t = table["t_s"]
    fig = _fig(12.0, 8.0)
    ncol = (len(pose_times) + 1) // 2
    grid = fig.add_gridspec(3, ncol, height_ratios=[1.2, 1.0, 1.0])
    ax = fig.add_subplot(grid[0, :])
    ax.plot(t, table["boom_q4_deg"], color="tab:orange", label="boom $q_4$")
    ax.plot(t, table["stick_q5_deg"], color="tab:blue", label="stick $q_5$")
    for i, (a, b) in enumerate(_moving_spans(t, table["boom_q4_deg"], table["stick_q5_deg"])):
        ax.axvspan(a, b, color="0.85", zorder=0, label="arm moving" if i == 0 else None)
    for tp in pose_times:
        ax.axvline(tp, color="0.4", linewidth=0.6, linestyle="--")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("joint angle [deg]")
    ax.set_title("(a) Boom and stick angles (dashed lines: times of the sketches below)")
    ax.legend(loc="upper right", fontsize=9)
    ax.set_xlim(t[0], t[-1])
    _style(ax)
    for j, tp in enumerate(pose_times):
        i = int(np.argmin(np.abs(t - tp)))
        sub = fig.add_subplot(grid[1 + j // ncol, j % ncol])
        _sketch(sub, {k: float(v[i]) for k, v in table.items()}, x0)
        sub.set_title(
            f"t = {t[i]:.1f} s: base {-table['pitch_q3_deg'][i]:.1f}° forward", fontsize=9
        )
        if j % ncol == 0:
            sub.set_ylabel("y [m]", fontsize=9)
        if j // ncol == 1:
            sub.set_xlabel("x [m]", fontsize=9)
    fig.suptitle(
        "Figure 5 — link motions during the pick and place (valve-driven, 5,000 kg "
        "at the grapple; springs drawn while an edge is on the ground)",
        fontsize=11,
    )
    return fig


# ---------------------------------------------------------------------------- Figure 6
def figure_base_motion(table: Mapping[str, Any]) -> Figure:
    """Figure 6: base rotation with its tip-over threshold, front- and rear-edge movement."""
    t = table["t_s"]
    fig = _fig(10.0, 8.5)
    axes = fig.subplots(3, 1, sharex=True, height_ratios=[1.4, 1.0, 1.0])
    lifted = table["phase"] == 2
    ax = axes[0]
    ax.plot(
        t,
        table["forward_rotation_deg"],
        color="tab:blue",
        linewidth=2,
        label="forward rotation of the base $-q_3$",
    )
    ax.plot(
        t,
        table["no_return_rotation_deg"],
        **THRESHOLD,
        label="tip-over threshold: static point of no return",
    )
    ax.set_ylabel("rotation [deg]")
    ax.set_title("(a) Base rotation (forward over the front edge B positive)")
    peak = int(np.argmax(table["forward_rotation_deg"]))
    ax.annotate(
        f"peak {table['forward_rotation_deg'][peak]:.1f}° at {t[peak]:.1f} s",
        (t[peak], table["forward_rotation_deg"][peak]),
        xytext=(30, 12),
        textcoords="offset points",
        fontsize=9,
        arrowprops={"arrowstyle": "->", "color": "0.3"},
    )
    ax.set_ylim(-2.0, max(30.0, 1.1 * table["forward_rotation_deg"][peak]))
    axes[1].plot(t, table["front_edge_mm"], color="tab:green", linewidth=2, label="front edge B")
    axes[1].set_ylabel("height − $x_0$ [mm]")
    axes[1].set_title("(b) Front edge movement (spring deflection, negative = compressed)")
    axes[2].plot(t, table["rear_edge_mm"], color="tab:purple", linewidth=2, label="rear edge A")
    axes[2].set_ylabel("height − $x_0$ [mm]")
    axes[2].set_title("(c) Rear edge movement (positive = off the ground)")
    axes[2].set_xlabel("time t [s]")
    for a in axes:
        for i, (lo, hi) in enumerate(_runs(t, lifted)):
            a.axvspan(
                lo,
                hi,
                color="mistyrose",
                zorder=0,
                label="rear edge off the ground" if i == 0 else None,
            )
        a.axhline(0.0, color="0.3", linewidth=0.8)
        a.legend(loc="upper left", fontsize=9)
        a.set_xlim(t[0], t[-1])
        _style(a)
    fig.suptitle(
        "Figure 6 — base motion during the pick and place (k = 3.5e6 N/m, B = 1.5e5 N·s/m)",
        fontsize=11,
    )
    return fig


def _runs(t: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """Time intervals where ``mask`` holds."""
    out, start = [], None
    for ti, m in zip(t, mask, strict=True):
        if m and start is None:
            start = ti
        elif not m and start is not None:
            out.append((start, ti))
            start = None
    if start is not None:
        out.append((start, t[-1]))
    return out


# ---------------------------------------------------------------------------- Figures 7, 8
def _members(
    series: Mapping[str, Any], cases: Mapping[str, Any], drive: str
) -> list[dict[str, Any]]:
    """The case-table rows of the cases plotted in ``series`` for ``drive``."""
    out = []
    for i, name in enumerate(cases["case"]):
        if name in series and cases["drive"][i] == drive:
            out.append({k: v[i] for k, v in cases.items()})
    return out


def _variants(
    ax: Axes,
    series: Mapping[str, Any],
    cases: Mapping[str, Any],
    drive: str,
    param: str,
    title: str,
) -> None:
    t = series["t_s"]
    rows = _members(series, cases, drive)
    compliant = sorted((r for r in rows if r["contact"] == "compliant"), key=lambda r: r[param])
    sym, unit = ("k", "N/m") if param == "k_N_per_m" else ("B", "N·s/m")
    peaks = []
    for r, color in zip(compliant, _ramp(len(compliant)), strict=True):
        rot = series[r["case"]]
        peaks.append(np.nanmax(rot))
        what = "fell over" if r["fell"] else f"peak {np.nanmax(rot):.1f}°"
        ax.plot(t, rot, color=color, linewidth=1.8, label=f"{sym} = {sci(r[param])} {unit}: {what}")
    for r in rows:
        if r["contact"] == "rigid":
            rot = series[r["case"]]
            peaks.append(np.nanmax(rot))
            ax.plot(t, rot, **RIGID, label=f"rigid contact: peak {np.nanmax(rot):.1f}°")
    ax.plot(
        t, series[limit_name(drive)], **THRESHOLD, label="tip-over threshold (static, nominal run)"
    )
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("forward rotation $-q_3$ [deg]")
    ax.set_title(title, fontsize=10)
    ax.set_ylim(-1.0, 1.35 * max(peaks))
    ax.set_xlim(0.0, float(t[-1]))
    ax.legend(loc="upper left", fontsize=8)
    _style(ax)


def _zoom(ax: Axes, series: Mapping[str, Any], cases: Mapping[str, Any], drive: str) -> None:
    """Inset around the peak of the compliant cases (their differences are small)."""
    t = series["t_s"]
    rows = [r for r in _members(series, cases, drive) if r["contact"] == "compliant"]
    rows.sort(key=lambda r: r["b_Ns_per_m"])
    curves = [series[r["case"]] for r in rows]
    i = int(np.nanargmax(curves[0]))
    window = (t > t[i] - 0.6) & (t < t[i] + 0.4)
    hi = max(np.nanmax(c[window]) for c in curves)
    lo = max(min(np.nanmin(c[window]) for c in curves), hi - 1.2)
    # right of the peak, where the curves have settled near zero
    inset = ax.inset_axes((0.71, 0.4, 0.27, 0.5))
    for c, color in zip(curves, _ramp(len(curves)), strict=True):
        inset.plot(t[window], c[window], color=color, linewidth=1.6)
    inset.set_xlim(t[window][0], t[window][-1])
    inset.set_ylim(lo, hi + 0.15 * (hi - lo))
    inset.set_title("zoom on the peak [s, deg]", fontsize=8)
    inset.tick_params(labelsize=7)
    inset.grid(True, alpha=0.3)


def _ramp(n: int) -> list[Any]:
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    return [cmap(x) for x in np.linspace(0.0, 0.85, n)]


def _figure_variants(
    series: Mapping[str, Any], cases: Mapping[str, Any], param: str, number: int, what: str
) -> Figure:
    fig = _fig(15.0, 5.2)
    axes = fig.subplots(1, 3, width_ratios=[1.25, 1.25, 0.8])
    for ax, drive, name in (
        (axes[0], "valves", "(a) Valve-driven task"),
        (axes[1], "prescribed", "(b) Prescribed joint motion"),
    ):
        _variants(ax, series, cases, drive, param, f"{name}, {what}")
        if param == "b_Ns_per_m":
            _zoom(ax, series, cases, drive)
    ax = axes[2]
    sym, unit = ("k", "N/m") if param == "k_N_per_m" else ("B", "N·s/m")
    for drive, marker in (("valves", "o"), ("prescribed", "s")):
        rows = _members(series, cases, drive)
        comp = sorted((r for r in rows if r["contact"] == "compliant"), key=lambda r: r[param])
        x = [r[param] for r in comp]
        line = ax.plot(
            x,
            [r["peak_rotation_deg"] for r in comp],
            marker=marker,
            linewidth=1.5,
            label=f"{drive}: compliant",
        )[0]
        for r in comp:
            if r["fell"]:
                ax.annotate(
                    "fell",
                    (r[param], r["peak_rotation_deg"]),
                    xytext=(6, -3),
                    textcoords="offset points",
                    fontsize=8,
                )
        rigid = [r["peak_rotation_deg"] for r in rows if r["contact"] == "rigid"]
        ax.axhline(
            rigid[0],
            color=line.get_color(),
            linestyle="--",
            linewidth=1.2,
            label=f"{drive}: rigid contact",
        )
        ax.set_xscale("log")
        ax.set_xticks(x, [sci(v) for v in x])
        ax.minorticks_off()
    ax.set_xlabel(f"{sym}, both edges [{unit}]")
    ax.set_ylabel("peak forward rotation [deg]")
    ax.set_ylim(bottom=0.0)
    ax.set_title("(c) Peak rotation (from the case table)", fontsize=10)
    ax.legend(fontsize=8)
    _style(ax)
    fig.suptitle(
        f"Figure {number} — effect of the suspension {what.split(',')[0]} "
        "(pick and place, 5,000 kg)",
        fontsize=11,
    )
    return fig


def figure_stiffness(series: Mapping[str, Any], cases: Mapping[str, Any]) -> Figure:
    """Figure 7: stiffness variants at the nominal damping, and the rigid-contact model."""
    return _figure_variants(series, cases, "k_N_per_m", 7, "stiffness, B = 1.5e5 N·s/m")


def figure_damping(series: Mapping[str, Any], cases: Mapping[str, Any]) -> Figure:
    """Figure 8: damping variants at the nominal stiffness, and the rigid-contact model."""
    return _figure_variants(series, cases, "b_Ns_per_m", 8, "damping, k = 3.5e6 N/m")


# ---------------------------------------------------------------------------- stability map
def _grid(
    table: Mapping[str, Any], k: float, column: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    sub = select(table, "k_N_per_m", k)
    reaches = np.unique(sub["reach_m"])
    payloads = np.unique(sub["payload_kg"])
    z = np.full((payloads.size, reaches.size), np.nan)
    for r, m, v in zip(sub["reach_m"], sub["payload_kg"], sub[column], strict=True):
        z[np.searchsorted(payloads, m), np.searchsorted(reaches, r)] = v
    return reaches, payloads, z


def _cell_edges(x: np.ndarray) -> np.ndarray:
    if x.size == 1:
        return np.array([x[0] - 0.5, x[0] + 0.5])
    mid = 0.5 * (x[1:] + x[:-1])
    return np.concatenate([[2 * x[0] - mid[0]], mid, [2 * x[-1] - mid[-1]]])


def _overlay_chart(ax: Axes, chart: Mapping[str, Any], k: float) -> None:
    rows = select(select(chart, "contact", "compliant"), "k_N_per_m", k)
    ax.plot(
        rows["reach_m"], rows["static_tipping_load_kg"], **THRESHOLD, label="static tipping load"
    )
    ax.plot(
        rows["reach_m"],
        rows["rated_load_kg"],
        color="tab:blue",
        linewidth=1.8,
        label="rated load (ISO 10567, 75 %)",
    )


def _liftoff_boundary(
    ax: Axes, reaches: np.ndarray, payloads: np.ndarray, lifted: np.ndarray
) -> None:
    """Step line below the lightest payload that lifts the rear edge, per reach."""
    xe, ye = _cell_edges(reaches), _cell_edges(payloads)
    xs, ys = [], []
    for j in range(reaches.size):
        rows = np.nonzero(lifted[:, j])[0]
        y = ye[rows[0]] if rows.size else ye[-1]
        xs += [xe[j], xe[j + 1]]
        ys += [y, y]
    ax.plot(xs, ys, color="black", linewidth=2.2, label="dynamic lift-off onset (this grid)")


def _map_legend(fig: Figure, ax: Axes) -> None:
    """The overlays' legend below the panels (inside, it would hide cells)."""
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncol=3, fontsize=9)


def _map_axes(ax: Axes, reaches: np.ndarray, payloads: np.ndarray, k: float) -> None:
    ax.set_xlabel("dump reach R from the boom foot [m]")
    ax.set_ylabel("payload [kg]")
    ax.set_title(f"k = {sci(k)} N/m (both edges)", fontsize=10)
    xe, ye = _cell_edges(reaches), _cell_edges(payloads)
    ax.set_xlim(xe[0], xe[-1])
    ax.set_ylim(ye[0], ye[-1])
    ax.tick_params(labelsize=9)


def figure_rotation_map(table: Mapping[str, Any], chart: Mapping[str, Any]) -> Figure:
    """Heat maps of the peak forward rotation over reach × payload, one panel per stiffness."""
    ks = sorted(set(table["k_N_per_m"]))
    fig = _fig(5.2 * len(ks) + 1.0, 5.6)
    axes = np.atleast_1d(fig.subplots(1, len(ks), sharey=True))
    bounds = [0, 0.5, 1, 2, 4, 6, 8, 10, 15, 20, 30]
    cmap = ListedColormap(
        [
            "#fff7ec",
            "#fee8c8",
            "#fdd49e",
            "#fdbb84",
            "#fc8d59",
            "#ef6548",
            "#d7301f",
            "#b30000",
            "#7f0000",
            "#4d0000",
        ]
    ).with_extremes(over="#262626")
    norm = BoundaryNorm(bounds, cmap.N)
    mesh = None
    for ax, k in zip(axes, ks, strict=True):
        reaches, payloads, z = _grid(table, k, "peak_rotation_deg")
        _, _, fell = _grid(table, k, "fell")
        _, _, lift = _grid(table, k, "liftoff_s")
        shown = np.where(fell > 0, 1e3, z)
        mesh = ax.pcolormesh(
            _cell_edges(reaches),
            _cell_edges(payloads),
            shown,
            cmap=cmap,
            norm=norm,
            edgecolors="white",
            linewidth=0.5,
        )
        for i, m in enumerate(payloads):
            for j, r in enumerate(reaches):
                text = "fell" if fell[i, j] > 0 else f"{z[i, j]:.1f}"
                dark = fell[i, j] > 0 or z[i, j] >= 8
                ax.text(
                    r,
                    m,
                    text,
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="white" if dark else "black",
                )
        _overlay_chart(ax, chart, k)
        _liftoff_boundary(ax, reaches, payloads, np.isfinite(lift))
        _map_axes(ax, reaches, payloads, k)
    _map_legend(fig, axes[0])
    cbar = fig.colorbar(mesh, ax=list(axes), extend="max", shrink=0.9)
    cbar.set_label("peak forward rotation [deg] (black: fell over, |q3| > 57°)")
    t = DUMP_TIMES
    fig.suptitle(
        "Stability map — peak forward rotation of the base in the dump task\n(out to "
        f"reach R in {t[2] - t[1]:.1f} s, {t[3] - t[2]:.1f} s dwell, back in "
        f"{t[4] - t[3]:.1f} s; numbers in degrees)",
        fontsize=11,
    )
    return fig


def figure_lead_map(table: Mapping[str, Any], chart: Mapping[str, Any]) -> Figure:
    """Heat maps of the monitor's WARNING lead time before lift-off, one panel per stiffness."""
    ks = sorted(set(table["k_N_per_m"]))
    fig = _fig(5.2 * len(ks) + 1.0, 5.6)
    axes = np.atleast_1d(fig.subplots(1, len(ks), sharey=True))
    from matplotlib import colormaps

    cmap = colormaps["viridis"].with_extremes(under="tab:red", bad="0.92")
    leads = np.asarray(table["warning_lead_s"])
    vmax = float(np.ceil(np.nanmax(leads[np.isfinite(leads)], initial=1.0)))
    mesh = None
    for ax, k in zip(axes, ks, strict=True):
        reaches, payloads, lead = _grid(table, k, "warning_lead_s")
        _, _, lift = _grid(table, k, "liftoff_s")
        _, _, warn = _grid(table, k, "first_warning_s")
        shown = np.where(np.isfinite(lift), np.nan_to_num(lead, nan=-1.0, neginf=-1.0), np.nan)
        mesh = ax.pcolormesh(
            _cell_edges(reaches),
            _cell_edges(payloads),
            np.ma.masked_invalid(shown),
            cmap=cmap,
            vmin=0.0,
            vmax=vmax,
            edgecolors="white",
            linewidth=0.5,
        )
        for i, m in enumerate(payloads):
            for j, r in enumerate(reaches):
                if np.isfinite(lift[i, j]):
                    text = f"{lead[i, j]:.2f}" if np.isfinite(lead[i, j]) else "none"
                    color = (
                        "white" if np.isfinite(lead[i, j]) and lead[i, j] < 0.6 * vmax else "black"
                    )
                else:
                    text = "W" if np.isfinite(warn[i, j]) else "OK"
                    color = "tab:red" if text == "W" else "0.45"
                ax.text(r, m, text, ha="center", va="center", fontsize=7, color=color)
        _overlay_chart(ax, chart, k)
        _liftoff_boundary(ax, reaches, payloads, np.isfinite(lift))
        _map_axes(ax, reaches, payloads, k)
    _map_legend(fig, axes[0])
    cbar = fig.colorbar(mesh, ax=list(axes), extend="both", shrink=0.9)
    cbar.set_label("WARNING lead before rear-edge lift-off [s] (red: late or none)")
    fig.suptitle(
        "Stability map — tip-over monitor's first WARNING ahead of rear-edge lift-off "
        "[s]\ngrey: no lift-off ('W': WARNING raised anyway, 'OK': none); 'none': "
        "lift-off without a prior WARNING",
        fontsize=11,
    )
    return fig


def figure_load_chart(
    chart: Mapping[str, Any], table: Mapping[str, Any], paper_point: tuple[float, float]
) -> Figure:
    """Load chart: static tipping and rated loads over reach, and the dynamic map's boundaries.

    Args:
        chart: the load-chart table.
        table: the stability-map table (for the dynamic lift-off and fall boundaries).
        paper_point: ``(reach [m], payload [kg])`` of the paper task's dump.
    """
    fig = _fig(9.0, 6.0)
    ax = fig.add_subplot()
    comp = select(chart, "contact", "compliant")
    ks = sorted(set(comp["k_N_per_m"]))
    for k, color in zip(ks, _ramp(len(ks)), strict=True):
        rows = select(comp, "k_N_per_m", k)
        ax.plot(
            rows["reach_m"],
            rows["static_tipping_load_kg"],
            color=color,
            linewidth=1.6,
            label=f"static tipping load, springs k = {sci(k)} N/m",
        )
    rig = select(chart, "contact", "rigid")
    ax.plot(
        rig["reach_m"],
        rig["static_tipping_load_kg"],
        **THRESHOLD,
        label="static tipping load, rigid level ground",
    )
    k_nom = K_NOMINAL if K_NOMINAL in ks else ks[len(ks) // 2]
    nom = select(comp, "k_N_per_m", k_nom)
    ax.plot(
        nom["reach_m"],
        nom["rated_load_kg"],
        color="tab:blue",
        linewidth=2.2,
        label=f"rated load = 75 % of the tipping load on springs k = {sci(k_nom)} (ISO 10567)",
    )
    reaches, payloads, lift = _grid(table, k_nom, "liftoff_s")
    _, _, fell = _grid(table, k_nom, "fell")
    first_lift = [
        payloads[np.isfinite(lift[:, j])].min() if np.isfinite(lift[:, j]).any() else np.nan
        for j in range(reaches.size)
    ]
    first_fall = [
        payloads[fell[:, j] > 0].min() if (fell[:, j] > 0).any() else np.nan
        for j in range(reaches.size)
    ]
    step = float(np.min(np.diff(payloads))) if payloads.size > 1 else 0.0
    ax.plot(
        reaches,
        first_lift,
        "^",
        color="darkorange",
        markersize=11,
        markeredgecolor="k",
        label=f"dump task: lightest payload of the grid (steps of {step:.0f} kg) lifting "
        f"the rear edge (k = {sci(k_nom)})",
    )
    ax.plot(
        reaches,
        first_fall,
        "X",
        color="black",
        markersize=7,
        label=f"dump task: lightest payload of the grid that fell over (k = {sci(k_nom)})",
    )
    ax.plot(
        *paper_point,
        "*",
        color="tab:red",
        markersize=15,
        label="the paper's task: 5,000 kg at its dump pose",
    )
    ax.set_xlabel("reach R of the grapple from the boom foot [m] (front edge B at 1.0 m)")
    ax.set_ylabel("payload at the grapple [kg]")
    ax.set_ylim(bottom=0.0)
    ax.set_title(
        "Load chart: quasi-static capacity against the dynamic task (grapple "
        "0.6 m below the boom foot)",
        fontsize=11,
    )
    ax.legend(fontsize=8, loc="lower left")
    _style(ax)
    return fig
