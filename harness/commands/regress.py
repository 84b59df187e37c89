"""`harness regress`: fly the regression matrix (ci/matrix.toml) through the campaign engine and compare each
flight's tracking metrics with ci/baselines.json: a table of baseline / now / Δ, exit 1 when a metric is worse
than its baseline beyond its tolerance or a flight did not complete; JUnit XML and a Markdown summary for CI.
`--update` rewrites the baselines from this run and says what changed."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from rich.console import Console
from rich.table import Table

from harness.campaign.campaign import fly_campaign
from harness.campaign.flight import plan_once
from harness.commands.args import (
    DEFAULT_OUT,
    add_engine_arguments,
    add_param_argument,
    engine_from_args,
    param_overrides_from_args,
)
from harness.console import report_console
from harness.regress import (
    DEFAULT_MATRIX,
    compare,
    fmt_value,
    load_baselines,
    load_matrix,
    markdown,
    save_baselines,
    update_baselines,
    write_junit,
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("regress", help="the tracking-error regression: fly ci/matrix.toml, compare with "
                                       "ci/baselines.json (JUnit XML, Markdown)", description=__doc__)
    p.add_argument("--matrix", type=Path, default=DEFAULT_MATRIX, metavar="TOML",
                   help="the flights and tolerances (default ci/matrix.toml)")
    p.add_argument("--baselines", type=Path, default=None, metavar="JSON",
                   help="baselines file (default: the matrix's `baselines`, ci/baselines.json)")
    p.add_argument("--update", action="store_true", help="rewrite the baselines from this run; say what changed")
    p.add_argument("--junit", type=Path, default=None, metavar="OUT.xml", help="JUnit XML: one test case per "
                                                                               "flight and metric")
    p.add_argument("--summary", type=Path, default=None, metavar="OUT.md",
                   help="Markdown summary (default DIR/regress.md, and appended to $GITHUB_STEP_SUMMARY if set)")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT / "regress", metavar="DIR",
                   help="where the flights go (default flightlogs/regress; always flown afresh)")
    p.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1), metavar="N",
                   help="flights at a time (default 2)")
    add_engine_arguments(p)
    add_param_argument(p)
    p.set_defaults(run=run, autopilots=(), px4_build=None)


def run(args: argparse.Namespace) -> int:
    console, err = report_console(), Console(stderr=True)
    m = load_matrix(args.matrix, param_overrides_from_args(args))
    baselines_path = args.baselines or m.baselines
    old = load_baselines(baselines_path)
    args.autopilots = tuple(dict.fromkeys(s.autopilot for s in m.specs))
    plans = {name: plan_once(name) for name in dict.fromkeys(s.scenario for s in m.specs)}
    rows, run_info = fly_campaign(engine_from_args(args), m.specs, plans, args.out, err, resume=False)
    if run_info["interrupted"]:
        raise KeyboardInterrupt
    if args.update:
        flights, changes = update_baselines(m, rows, old)
        save_baselines(baselines_path, m, flights)
        console.print(f"baselines written to {baselines_path}: {len(changes)} change(s)")
        for line in changes:
            console.print(f"  {line}")
        return 0 if all(r.completed for r in rows) else 1
    checks = compare(m, rows, old)
    print_checks(console, checks)
    md = markdown(checks)
    summary = args.summary or args.out / "regress.md"
    summary.parent.mkdir(parents=True, exist_ok=True)
    summary.write_text(md)
    if os.environ.get("GITHUB_STEP_SUMMARY"):
        with open(os.environ["GITHUB_STEP_SUMMARY"], "a") as f:
            f.write(md)
    if args.junit:
        write_junit(checks, args.junit)
    failed = [c for c in checks if not c.ok]
    console.print(f"{len(checks) - len(failed)} of {len(checks)} checks passed on {len(rows)} flights; "
                  f"summary {summary}" + (f", JUnit {args.junit}" if args.junit else ""))
    for c in failed:
        console.print(f"[red]REGRESSION[/] {c.flight} {c.metric}: {c.message}")
    return 1 if failed else 0


def print_checks(console: Console, checks: list) -> None:
    table = Table(title="tracking-error regression: baseline / now / Δ")
    for name in ("flight", "metric", "baseline", "now", "Δ", "tolerance", "result"):
        table.add_column(name, justify="left" if name in ("flight", "metric", "result") else "right")
    for c in checks:
        delta = "" if c.delta is None else f"{c.delta:+.4g}"
        table.add_row(c.flight, c.metric, fmt_value(c.baseline), fmt_value(c.now), delta,
                      "" if c.tolerance is None else f"{c.tolerance:.4g}",
                      "ok" if c.ok else f"[red]WORSE[/] {c.message}")
    console.print(table)
