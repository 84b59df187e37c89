"""A campaign's files: campaign.csv (one row per flight) and campaign.json (settings, versions, summary)."""

from __future__ import annotations

import csv
import importlib.metadata
import json
import math
import platform
import subprocess
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from harness.campaign.row import WALL_COLUMNS, Row

REPO = Path(__file__).resolve().parents[2]
PACKAGES = ("coverage-harness", "jsbsim", "mavsdk", "pymavlink", "numpy", "elkai", "ray")


def columns(rows: Sequence[Row]) -> list[str]:
    """Every row's columns in first-seen order (scenarios with other region names add their coverage columns)."""
    return list(dict.fromkeys(k for r in rows for k in r.record()))


def write_csv(rows: Sequence[Row], path: Path) -> Path:
    names = columns(rows)
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=names, restval="")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if v is None else v) for k, v in r.record().items()})
    tmp.replace(path)
    return path


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            continue
    try:
        commit = subprocess.run(["git", "-C", str(REPO), "describe", "--always", "--dirty"], capture_output=True,
                                text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.TimeoutExpired):
        commit = ""
    if commit:
        out["git"] = commit
    return out


def _numeric(rows: Sequence[Row]) -> dict[str, list[float]]:
    values: dict[str, list[float]] = {}
    for r in rows:
        for k, v in r.metrics.items():
            if isinstance(v, int | float) and not isinstance(v, bool) and k not in WALL_COLUMNS and math.isfinite(v):
                values.setdefault(k, []).append(float(v))
    return values


def summary(rows: Sequence[Row]) -> dict[str, Any]:
    """Counts, failures with their reasons, each fault flight's reaction, and each metric's median / min / max
    over the completed flights of each scenario."""
    out: dict[str, Any] = {"flights": len(rows), "completed": sum(r.completed for r in rows),
                           "failed": {r.spec.key: r.reason for r in rows if r.failed},
                           "faults": {r.spec.key: fault_reaction(r) for r in rows if r.spec.fault != "none"},
                           "scenarios": {}}
    for name in dict.fromkeys(r.spec.scenario for r in rows):
        done = [r for r in rows if r.spec.scenario == name and r.completed]
        out["scenarios"][name] = {
            "completed": len(done),
            "plan_length_m": next((r.plan_length_m for r in rows if r.spec.scenario == name), None),
            "metrics": {k: {"median": float(np.median(v)), "min": min(v), "max": max(v)}
                        for k, v in _numeric(done).items()},
        }
    return out


FAULT_COLUMNS = ("fault_t_s", "first_reaction_mode", "time_to_first_reaction_s", "reaction_mode", "time_to_reaction_s",
                 "reached_home", "landed", "fence_breaches_after_fault", "battery_left_pct", "log_complete")
"""What a fault flight's row says of the reaction (its score's failsafe section, `failsafe.0.*` columns)."""


def fault_reaction(row: Row) -> dict[str, Any]:
    """The fault, how the flight ended, and the reaction's columns of its row."""
    return {"fault": row.spec.fault, "status": row.status, "reason": row.reason,
            **{k: row.metrics.get(f"failsafe.0.{k}") for k in FAULT_COLUMNS}}


def write_json(path: Path, rows: Sequence[Row], settings: dict[str, Any], run: dict[str, Any]) -> Path:
    """`settings`: what was asked (the matrix); `run`: how it ran (engine, workers, wall time)."""
    doc = {"settings": settings, "versions": versions(), "run": run, "summary": summary(rows)}
    path.write_text(json.dumps(doc, indent=1))
    return path
