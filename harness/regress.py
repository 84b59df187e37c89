"""The tracking-error regression: a matrix of flights (ci/matrix.toml) flown through the campaign engine and
compared metric by metric with their baselines (ci/baselines.json); JUnit XML and a Markdown summary for CI.

A metric fails when it is worse than its baseline by more than its tolerance, max(abs, rel × |baseline|)
("worse" is higher, or lower for metrics marked `worse = "lower"` such as coverage); a flight fails when it
did not complete the mission or has no baseline."""

from __future__ import annotations

import datetime as dt
import fnmatch
import json
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness.campaign.report import versions
from harness.campaign.row import Row
from harness.campaign.spec import FlightSpec, matrix
from harness.tomlfile import read_toml
from planner.errors import InputError

REPO = Path(__file__).resolve().parent.parent
DEFAULT_MATRIX = REPO / "ci" / "matrix.toml"
COMPLETED = "completed"


@dataclass(frozen=True)
class Tolerance:
    abs: float = 0.0
    rel: float = 0.0
    worse: str = "higher"

    def allowed(self, baseline: float) -> float:
        return max(self.abs, self.rel * abs(baseline))


@dataclass(frozen=True)
class Matrix:
    path: Path
    specs: list[FlightSpec]
    metrics: dict[str, Tolerance]
    """Metric name patterns (fnmatch, e.g. `coverage_ratio.regions.*`) → tolerance; only these are baselined."""
    baselines: Path

    def tolerance(self, metric: str) -> Tolerance | None:
        return next((t for pattern, t in self.metrics.items() if fnmatch.fnmatchcase(metric, pattern)), None)


def load_matrix(path: Path, extra_params: dict[str, float] | None = None) -> Matrix:
    doc = read_toml(path, "regression matrix")
    try:
        f = doc["flights"]
        params = {str(k): float(v) for k, v in f.get("params", {}).items()} | (extra_params or {})
        scenarios = [str(Path(path).parent / s) if s.endswith(".json") else s for s in f["scenarios"]]
        specs = matrix(scenarios, [float(w) for w in f.get("wind_m_s", [0])],
                       [float(d) for d in f.get("wind_dir_deg", [270])], list(f.get("turbulence", ["none"])),
                       [int(s) for s in f.get("seeds", [1])], list(f.get("gust", ["none"])),
                       (str(f.get("autopilot", "embedded")),), params)
        metrics = {}
        for pattern, t in doc["tolerances"].items():
            tol = Tolerance(float(t.get("abs", 0.0)), float(t.get("rel", 0.0)), str(t.get("worse", "higher")))
            if tol.worse not in ("higher", "lower"):
                raise InputError(f"{path}: tolerance {pattern}: worse must be 'higher' or 'lower'")
            metrics[pattern] = tol
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{path}: needs [flights] scenarios = [...] and a [tolerances] table of "
                         f"metric = {{ abs = …, rel = … }} ({type(exc).__name__}: {exc})") from None
    baselines = Path(path).parent / doc.get("baselines", "baselines.json")
    return Matrix(Path(path), specs, metrics, baselines)


def baselined(m: Matrix, row: Row) -> dict[str, Any]:
    """The row's metrics that the matrix has tolerances for."""
    return {k: v for k, v in row.metrics.items() if m.tolerance(k) is not None}


def load_baselines(path: Path) -> dict[str, dict[str, Any]]:
    if not path.is_file():
        return {}
    try:
        return json.loads(path.read_text())["flights"]
    except (ValueError, KeyError) as exc:
        raise InputError(f"{path}: not a baselines file ({exc})") from None


@dataclass(frozen=True)
class Check:
    flight: str
    metric: str
    baseline: float | bool | None
    now: float | bool | None
    tolerance: float | None
    ok: bool
    message: str

    @property
    def delta(self) -> float | None:
        if isinstance(self.baseline, bool) or isinstance(self.now, bool) or self.baseline is None or self.now is None:
            return None
        return self.now - self.baseline


def _finite(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def compare(m: Matrix, rows: list[Row], baselines: dict[str, dict[str, Any]]) -> list[Check]:
    """One check per flight and metric: completion first, then every baselined metric."""
    checks = []
    for row in rows:
        name = row.spec.label
        base = baselines.get(name)
        checks.append(Check(name, COMPLETED, base.get(COMPLETED) if base else None, row.completed, None,
                            row.completed and base is not None,
                            ("" if row.completed else f"did not complete: {row.reason}")
                            + ("" if base else ("; " if not row.completed else "")
                               + "no baseline (harness regress --update)")))
        if base is None:
            continue
        now = baselined(m, row)
        for metric, b in base["metrics"].items():
            tol = m.tolerance(metric)
            if tol is None or b is None:
                continue
            v = now.get(metric)
            if not _finite(v):
                checks.append(Check(name, metric, b, None, tol.allowed(b), False, "no value now"))
                continue
            worse_by = (v - b) if tol.worse == "higher" else (b - v)
            allowed = tol.allowed(b)
            ok = worse_by <= allowed
            checks.append(Check(name, metric, b, v, allowed, ok,
                                "" if ok else f"worse by {worse_by:.4g} (tolerance {allowed:.4g})"))
    return checks


def update_baselines(m: Matrix, rows: list[Row], old: dict[str, dict[str, Any]]) -> tuple[dict, list[str]]:
    """New baselines from the completed rows (an incomplete flight keeps its old baseline) and what changed."""
    flights = dict(old)
    changes = []
    for row in rows:
        name = row.spec.label
        if not row.completed:
            changes.append(f"{name}: not completed ({row.reason}); its baseline is left as it was")
            continue
        new = {k: v for k, v in baselined(m, row).items() if _finite(v)}
        before = old.get(name, {}).get("metrics")
        if before is None:
            changes.append(f"{name}: new baseline")
        else:
            for k in sorted(set(before) | set(new)):
                a, b = before.get(k), new.get(k)
                if a is None or b is None or abs(a - b) > 1e-9 * max(1.0, abs(a)):
                    changes.append(f"{name} {k}: {fmt_value(a)} → {fmt_value(b)}")
        flights[name] = {COMPLETED: True, "metrics": new, "spec": row.spec.to_dict()}
    for name in sorted(set(old) - {r.spec.label for r in rows}):
        flights.pop(name)
        changes.append(f"{name}: removed (no longer in the matrix)")
    return flights, changes


def save_baselines(path: Path, m: Matrix, flights: dict) -> None:
    doc = {"matrix": str(m.path.name), "updated": dt.datetime.now(dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
           "versions": versions(), "flights": dict(sorted(flights.items()))}
    path.write_text(json.dumps(doc, indent=1) + "\n")


def fmt_value(v: Any) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def write_junit(checks: list[Check], path: Path, suite: str = "harness regress") -> Path:
    """One test case per flight and metric (classname = flight, name = metric)."""
    failures = sum(not c.ok for c in checks)
    root = ET.Element("testsuites", name=suite, tests=str(len(checks)), failures=str(failures))
    s = ET.SubElement(root, "testsuite", name=suite, tests=str(len(checks)), failures=str(failures), errors="0")
    for c in checks:
        case = ET.SubElement(s, "testcase", classname=f"regress.{c.flight}", name=c.metric, time="0")
        text = f"baseline {fmt_value(c.baseline)}, now {fmt_value(c.now)}"
        if not c.ok:
            ET.SubElement(case, "failure", message=f"{c.flight} {c.metric}: {c.message}").text = text
        else:
            ET.SubElement(case, "system-out").text = text
    ET.indent(root)
    path.parent.mkdir(parents=True, exist_ok=True)
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)
    return path


def markdown(checks: list[Check]) -> str:
    failed = [c for c in checks if not c.ok]
    flights = len({c.flight for c in checks})
    head = (f"## Tracking-error regression: {'FAILED' if failed else 'passed'}\n\n"
            f"{flights} flights, {len(checks)} checks, {len(failed)} worse than baseline beyond tolerance.\n\n")
    lines = ["| flight | metric | baseline | now | Δ | tolerance | |", "|---|---|---:|---:|---:|---:|---|"]
    for c in sorted(checks, key=lambda c: c.ok):
        delta = "" if c.delta is None else f"{c.delta:+.4g}"
        tol = "" if c.tolerance is None else f"{c.tolerance:.4g}"
        lines.append(f"| {c.flight} | {c.metric} | {fmt_value(c.baseline)} | {fmt_value(c.now)} | {delta} | {tol} | "
                     f"{'ok' if c.ok else '**' + c.message + '**'} |")
    return head + "\n".join(lines) + "\n"
