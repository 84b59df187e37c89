"""The preflight report: preflight.md, a self-contained preflight.html (plots inline as base64 PNG),
preflight.json, and the `.plan` to load into QGroundControl (the mission that was checked and flown)."""

from __future__ import annotations

import base64
import html
import io
import json
import shutil
from dataclasses import asdict
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Polygon as PolygonPatch

from harness.mission.qgc import write_qgc_plan
from harness.plan.plot import draw_plan
from harness.preflight.checks import CAUTION, GO, NA, NO_GO, Check, home_enu
from harness.preflight.run import PreflightReport

VERDICT_COLORS = {GO: "#1a9850", CAUTION: "#d9a400", NO_GO: "#d73027", NA: "#888888"}


def verdict_line(report: PreflightReport) -> str:
    if report.go:
        return "GO"
    return "NO-GO: " + "; ".join(f"{c.group}: {c.name} ({c.value})" for c in report.failures)


def ordered(checks: list[Check]) -> list[Check]:
    """Failing items first, then cautions, then the rest, each in check order."""
    rank = {NO_GO: 0, CAUTION: 1, GO: 2, NA: 3}
    return sorted(checks, key=lambda c: rank[c.verdict])


def write_report(report: PreflightReport, out_dir: Path, mission_file: Path | None) -> dict[str, Path]:
    """Writes everything into `out_dir`; returns the paths by kind. `mission_file` is a `.plan` given by the user,
    copied verbatim (it is what will be uploaded); otherwise the checked mission is written as a `.plan`."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {"plan": out_dir / "preflight.plan", "md": out_dir / "preflight.md", "html": out_dir / "preflight.html",
             "json": out_dir / "preflight.json"}
    if mission_file is not None:
        shutil.copyfile(mission_file, paths["plan"])
    else:
        write_qgc_plan(report.request.mission.mission, paths["plan"])
    figures = {"map": _map_png(report)}
    if report.flights:
        figures["flights"] = _flights_png(report)
    for name, png in figures.items():
        (out_dir / f"preflight-{name}.png").write_bytes(png)
    paths["md"].write_text(_markdown(report, list(figures)))
    paths["html"].write_text(_html(report, figures))
    paths["json"].write_text(json.dumps(_json(report), indent=1))
    return paths


def _header(report: PreflightReport) -> list[tuple[str, str]]:
    req = report.request
    m, c = req.mission, req.conditions
    return [
        ("mission", f"{m.scenario.name} ({m.kind}), {len(m.mission.items)} items, path "
                    f"{m.plan.total_length_m / 1000:.2f} km, {len(m.plan.segments)} segments"),
        ("forecast", f"wind {c.wind_m_s:g} m/s from {c.wind_from_deg:g}°, gust {c.gust_m_s:g} m/s"),
        ("battery", f"{c.battery_wh:g} Wh, reserve {c.reserve:.0%}"),
        ("parameters", str(req.params_path)),
        ("thresholds", str(req.limits.path)),
        ("autopilot", req.autopilot),
        ("flights", f"{len(report.flights)}" + (f" — {report.flights_note}" if report.flights_note else "")),
        ("wall time", f"{report.wall_time_s:.0f} s"),
    ]


def _flight_rows(report: PreflightReport) -> list[list[str]]:
    rows = []
    for f in report.flights:
        if not f.scored:
            rows.append([f.label, f"no: {f.row.reason}", "", "", "", "", ""])
            continue
        cover = ", ".join(f"{n} {r:.1%}" for n, r in f.coverage.items())
        done = {"completed": "yes", "failsafe": f"failsafe: {f.row.reason}"}.get(f.row.status, f"no: {f.row.reason}")
        rows.append([f.label, done, f"{f.metric('fence_breaches'):.0f}",
                     f"{f.metric('xte_segments_p95_m'):.2f}", cover, f"{f.metric('energy_wh'):.1f}",
                     f"{f.metric('path_time_s') / 60:.1f}"])
    return rows


FLIGHT_HEADER = ["wind", "completed", "fence breaches", "XTE p95 segments [m]", "coverage", "energy [Wh]",
                 "path time [min]"]


def _markdown(report: PreflightReport, figures: list[str]) -> str:
    lines = [f"# Preflight: {report.request.mission.scenario.name} — **{verdict_line(report)}**", ""]
    lines += [f"- {k}: {v}" for k, v in _header(report)]
    lines += ["", "| verdict | check | value | threshold | source | note |", "|---|---|---|---|---|---|"]
    for c in ordered(report.checks):
        cells = [c.verdict.upper(), f"{c.group}: {c.name}", c.value, c.threshold, c.source, c.note]
        lines.append("| " + " | ".join(x.replace("|", "/") for x in cells) + " |")
    if report.flights:
        lines += ["", "## SITL flights", "", "| " + " | ".join(FLIGHT_HEADER) + " |",
                  "|" + "---|" * len(FLIGHT_HEADER)]
        lines += ["| " + " | ".join(r) + " |" for r in _flight_rows(report)]
    lines += [""] + [f"![{name}](preflight-{name}.png)" for name in figures]
    lines += ["", "Load `preflight.plan` into QGroundControl: it is the mission these checks and flights used."]
    return "\n".join(lines) + "\n"


def _html(report: PreflightReport, figures: dict[str, bytes]) -> str:
    e = html.escape
    color = VERDICT_COLORS[GO if report.go else NO_GO]
    rows = "".join(
        f"<tr><td style='background:{VERDICT_COLORS[c.verdict]};color:white;font-weight:bold'>{e(c.verdict.upper())}"
        f"</td><td>{e(c.group)}: {e(c.name)}</td><td>{e(c.value)}</td><td>{e(c.threshold)}</td><td>{e(c.source)}"
        f"</td><td>{e(c.note)}</td></tr>" for c in ordered(report.checks))
    head = "".join(f"<tr><th>{e(k)}</th><td>{e(v)}</td></tr>" for k, v in _header(report))
    flights = ""
    if report.flights:
        flights = ("<h2>SITL flights</h2><table><tr>" + "".join(f"<th>{e(h)}</th>" for h in FLIGHT_HEADER) + "</tr>"
                   + "".join("<tr>" + "".join(f"<td>{e(x)}</td>" for x in r) + "</tr>" for r in _flight_rows(report))
                   + "</table>")
    imgs = "".join(f"<figure><img alt='{e(n)}' src='data:image/png;base64,{base64.b64encode(png).decode()}'>"
                   f"</figure>" for n, png in figures.items())
    title = e(f"Preflight: {report.request.mission.scenario.name}")
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>{title}</title><style>"
            "body{font-family:sans-serif;max-width:1200px;margin:auto}table{border-collapse:collapse;margin:1em 0}"
            "td,th{border:1px solid #ccc;padding:4px 8px;text-align:left;font-size:14px}img{max-width:100%}"
            f"</style></head><body><h1>{title}</h1><p style='font-size:28px;color:white;background:{color};"
            f"padding:8px'>{e(verdict_line(report))}</p><table>{head}</table>"
            f"<h2>Checks</h2><table><tr><th>verdict</th><th>check</th><th>value</th><th>threshold</th><th>source</th>"
            f"<th>note</th></tr>{rows}</table>{flights}{imgs}<p>Load <code>preflight.plan</code> into "
            "QGroundControl: it is the mission these checks and flights used.</p></body></html>\n")


def _json(report: PreflightReport) -> dict:
    return {
        "verdict": "go" if report.go else "no-go",
        "failing": [c.name for c in report.failures],
        "checks": [asdict(c) for c in ordered(report.checks)],
        "flights": [f.summary() for f in report.flights],
        "flights_note": report.flights_note,
        "wall_time_s": report.wall_time_s,
    }


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def _map_png(report: PreflightReport) -> bytes:
    """Fence, no-fly areas, regions and planned path, mission waypoints, and every flown track."""
    m = report.request.mission
    fig = Figure(figsize=(9, 9), dpi=110)
    ax = fig.subplots()
    ax.add_patch(PolygonPatch(m.fence.polygon_enu, closed=True, fill=False, edgecolor="#d73027", lw=1.5, ls="--",
                              label="fence"))
    for k, zone in enumerate(m.fence.exclusions):
        ax.add_patch(PolygonPatch(zone.vertices, closed=True, facecolor="#d73027", alpha=0.3,
                                  label="no-fly" if k == 0 else None))
    draw_plan(ax, m.plan)
    wps = np.vstack([home_enu(m), m.mission.positions_enu(m.plan.origin)[:, :2]])
    ax.plot(wps[:, 0], wps[:, 1], ".", color="#555555", ms=3, label="mission waypoints")
    cmap = matplotlib.colormaps["hsv"]
    for k, f in enumerate(report.flights):
        t = f.track
        if t is not None and len(t):
            ax.plot(t.enu_m[:, 0], t.enu_m[:, 1], lw=0.7, color=cmap(k / max(len(report.flights), 1)),
                    label=f"flown, wind {f.label}", ls="-" if f.fault == "none" else ":")
    xy = m.fence.polygon_enu
    ax.set_xlim(xy[:, 0].min() - 50, xy[:, 0].max() + 50)
    ax.set_ylim(xy[:, 1].min() - 50, xy[:, 1].max() + 50)
    ax.set_title(f"{m.scenario.name}: {verdict_line(report)[:80]}", fontsize=10)
    ax.legend(loc="best", fontsize=7)
    return _png(fig)


def _flights_png(report: PreflightReport) -> bytes:
    """Segment XTE p95 and the worst region's coverage against the wind bearing, with their thresholds."""
    rules = report.request.limits.flights
    scored = [f for f in report.flights if f.scored and f.fault == "none"]
    bearings = [f.from_deg for f in scored]
    p95 = [f.metric("xte_segments_p95_m") for f in scored]
    cover = [100 * min(f.coverage.values(), default=0.0) for f in scored]
    fig = Figure(figsize=(10, 4), dpi=110)
    a, b = fig.subplots(1, 2)
    a.bar(bearings, p95, width=20, color="#3182bd")
    a.axhline(rules.xte_segments_p95_m, color="#d73027", ls="--", label="threshold")
    a.set_xlabel("wind from [°]")
    a.set_ylabel("XTE p95 on segments [m]")
    b.bar(bearings, cover, width=20, color="#31a354")
    b.axhline(100 * rules.coverage_min, color="#d73027", ls="--", label="threshold")
    b.set_ylim(min(90.0, min(cover, default=90.0) - 1), 100.5)
    b.set_xlabel("wind from [°]")
    b.set_ylabel("worst region's coverage [%]")
    for ax in (a, b):
        ax.set_xticks(sorted(set(bearings)))
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle("SITL flights in the forecast wind, by direction", fontsize=10)
    return _png(fig)
