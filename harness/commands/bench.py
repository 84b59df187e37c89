"""`harness bench`: the measurements behind docs/BENCHMARKS.md (harness/bench/), each printed as Markdown rows
as they are measured."""

from __future__ import annotations

import argparse
from collections.abc import Iterable
from pathlib import Path

from planner.plan import SEARCHES
from planner.scenario import load_scenario


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="measure speed and solution quality (prints Markdown for docs/BENCHMARKS.md)")
    targets = p.add_subparsers(dest="target", required=True, metavar="TARGET")
    d = targets.add_parser("dubins", help="Dubins distance-matrix throughput (pairs/s)")
    d.add_argument("--size", type=int, default=1000, help="N for an N x N matrix (default 1000)")
    d.add_argument("--repeats", type=int, default=7)
    d.set_defaults(run=run_dubins)
    pl = targets.add_parser("planning", help="planning time and length of a scenario for given searches and steps")
    pl.add_argument("scenario")
    pl.add_argument("--search", choices=SEARCHES, nargs="+", default=["auto"])
    pl.add_argument("--heading-step", type=float, nargs="+", default=[5.0])
    pl.add_argument("--no-reentry", action="store_true")
    pl.add_argument("--repeats", type=int, default=1)
    pl.add_argument("--strips", choices=("thesis", "optimized"), nargs="+", default=["thesis"],
                    help="the thesis's centred, prolonged strips and/or --optimize-strips (default thesis)")
    pl.set_defaults(run=run_planning)
    sc = targets.add_parser("planning-scale", help="planning time and peak memory as segments per region and "
                                                   "regions grow (synthetic square fields in a row)")
    sc.add_argument("--segments", type=int, nargs="+", default=[5, 50, 100, 250, 500],
                    help="segments per region at its best heading (a square of that many footprints a side)")
    sc.add_argument("--regions", type=int, nargs="+", default=[1, 2, 4, 8])
    sc.add_argument("--heading-step", type=float, nargs="+", default=[5.0])
    sc.add_argument("--timeout", type=float, default=180.0, help="wall seconds per case before it is stopped")
    sc.set_defaults(run=run_planning_scale)
    sp = targets.add_parser("strips", help="cost of --optimize-strips' layouts against the thesis's segments, "
                                           "per region and grid heading")
    sp.add_argument("scenario")
    sp.add_argument("--heading-step", type=float, default=5.0)
    sp.add_argument("--repeats", type=int, default=7)
    sp.set_defaults(run=run_strips)
    lk = targets.add_parser("lkh", help="LKH against an exact solver on a scenario's own instances, per setting")
    lk.add_argument("scenario", help="a scenario's heading grid; two-squares@D for the experiments' layout D m "
                                     "apart; distance-sweep or radius-sweep for the sweeps' points at (0°, 0°) "
                                     "and (90°, 90°) compass")
    lk.add_argument("--exact", choices=("held-karp", "ilp"), default="held-karp",
                    help="the reference: Held-Karp (≤ 18 segments) or the HiGHS ILP (proven optima only)")
    lk.add_argument("--heading-step", type=int, default=10)
    lk.add_argument("--max-segments", type=int, default=None,
                    help="skip combinations with more (default 17 with Held-Karp, whose cost is exponential; "
                         "no limit with the ILP)")
    lk.add_argument("--no-reentry", action="store_true")
    lk.add_argument("--settings", nargs="+", default=["noon-bean:10:0", "symmetric:1:0", "symmetric:3:0",
                                                      "symmetric:3:300", "symmetric:10:300"],
                    help="FORMULATION:RUNS:MAX_TRIALS[:lkh-defaults] (0 trials = LKH's default, the dimension; "
                         "lkh-defaults = LKH's own candidate and move settings), or planner: the search's solve "
                         "and the final re-solve, as the experiments' sweeps report")
    lk.set_defaults(run=run_lkh)
    sim = targets.add_parser("sim", help="simulator side: JSBSim step, protocol cost, TCP lockstep loop")
    sim.set_defaults(run=run_sim)
    loop = targets.add_parser("loop", help="real-time factor of the SITL lockstep loop (simulator + embedded "
                                           "autopilot) with and without a MAVSDK client")
    loop.add_argument("--rate", type=int, nargs="+", default=[25, 50], help="exchange rates to measure (Hz)")
    loop.add_argument("--sim-seconds", type=float, default=300.0)
    loop.add_argument("--instance", type=int, default=31)
    loop.set_defaults(run=run_loop)
    rp = targets.add_parser("replay", help="harness replay of a log to an .rrd: read, match, send (wall and CPU)")
    rp.add_argument("log", type=Path, help="an .mcap of harness fly (or a .ulg with --plan)")
    rp.add_argument("--plan", type=Path, default=None)
    rp.add_argument("--repeats", type=int, default=3)
    rp.set_defaults(run=run_replay)


def _print(lines: Iterable[str]) -> int:
    for line in lines:
        print(line, flush=True)
    return 0


def run_dubins(args: argparse.Namespace) -> int:
    from harness.bench.planning import dubins

    return _print(dubins(args.size, args.repeats))


def run_planning(args: argparse.Namespace) -> int:
    from harness.bench.planning import planning

    return _print(planning(load_scenario(args.scenario), args.search, args.heading_step, args.strips,
                           args.no_reentry, args.repeats))


def run_planning_scale(args: argparse.Namespace) -> int:
    from harness.bench.planning import planning_scale

    return _print(planning_scale(args.segments, args.regions, args.heading_step, args.timeout))


def run_strips(args: argparse.Namespace) -> int:
    from harness.bench.planning import strips

    return _print(strips(load_scenario(args.scenario), args.heading_step, args.repeats))


def run_lkh(args: argparse.Namespace) -> int:
    from harness.bench.planning import lkh, lkh_instances

    name, cases = lkh_instances(args.scenario, args.no_reentry, args.heading_step, args.exact, args.max_segments)
    return _print(lkh(name, cases, args.exact, args.no_reentry, args.settings))


def run_sim(args: argparse.Namespace) -> int:
    from harness.bench import sim

    sim.main()
    return 0


def run_loop(args: argparse.Namespace) -> int:
    from harness.bench.loop import loop

    return _print(loop(args.rate, args.sim_seconds, args.instance))


def run_replay(args: argparse.Namespace) -> int:
    from harness.bench.replay import replay_stages

    return _print(replay_stages(args.log, args.plan, args.repeats))
