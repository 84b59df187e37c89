"""`harness bench`: the measurements behind docs/BENCHMARKS.md, each printed as Markdown rows.

Speed is measured here, never asserted in tests. Timings are medians over repeats (the machine is
shared and noisy); quote ratios and medians.
"""

from __future__ import annotations

import argparse
import itertools
import math
import os
import platform
import signal
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from planner.dubins import length_matrix
from planner.gtsp import FORMULATIONS, solve_exact, solve_lkh
from planner.plan import SEARCHES, plan_scenario
from planner.scenario import load_scenario
from planner.search import Problem, SolverOptions, evaluate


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


def run_loop(args: argparse.Namespace) -> int:
    """The lockstep loop's own cost: the aircraft on its gear, the autopilot running its loops and telemetry,
    with and without a MAVSDK client streaming. In-flight figures come from `harness fly` (its score's
    real-time factor), which adds guidance, logging and scoring."""
    import asyncio

    from harness.flight.gcs import ground_station, route_mavsdk_logs
    from harness.flight.sitl import Sitl, SitlOptions
    from harness.sim.server import SimConfig

    async def attached(sitl: Sitl, until_s: float) -> None:
        from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync

        async with ground_station(sitl.options.mavsdk_address) as system:
            async def drain() -> None:
                async for _ in TelemetryAsync(system).subscribe_position():
                    pass

            task = asyncio.ensure_future(drain())
            while sitl.simulator.sim_time_s < until_s:
                await asyncio.sleep(0.05)
            task.cancel()

    route_mavsdk_logs(None)
    print(_machine())
    print("| exchange rate | MAVSDK client attached | sim s | wall s | real-time factor |\n|---|---|---|---|---|")
    for rate in args.rate:
        for with_client in (False, True):
            with Sitl(SitlOptions(SimConfig(instance=args.instance), exchange_rate_hz=rate)) as sitl:
                t0, s0 = time.monotonic(), sitl.simulator.sim_time_s
                if with_client:
                    asyncio.run(attached(sitl, s0 + args.sim_seconds))
                else:
                    sitl.simulator.wait_for_sim_time(s0 + args.sim_seconds, wall_guard_s=600.0)
                wall, sim = time.monotonic() - t0, sitl.simulator.sim_time_s - s0
            print(f"| {rate} Hz | {'yes' if with_client else 'no'} | {sim:.0f} | {wall:.1f} | {sim / wall:.0f}× |",
                  flush=True)
    return 0


def run_replay(args: argparse.Namespace) -> int:
    """The replay's stages on one log, in this process (imports excluded): read the log, match the track as
    the score does, send every entity to an .rrd. Wall and CPU (process) time, medians over repeats."""
    import tempfile

    from harness.replay import load_flight
    from harness.replay.replay import open_recording, replay

    stages: dict[str, list[tuple[float, float]]] = {"read": [], "match + send + write .rrd": [], "total": []}
    for _ in range(args.repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        flight = load_flight(args.log, args.plan)
        w1, c1 = time.perf_counter(), time.process_time()
        with tempfile.TemporaryDirectory() as tmp:
            rec = open_recording([flight.name], save=Path(tmp) / "replay.rrd")
            replay([flight], rec)
            rec.disconnect()
        w2, c2 = time.perf_counter(), time.process_time()
        stages["read"].append((w1 - w0, c1 - c0))
        stages["match + send + write .rrd"].append((w2 - w1, c2 - c1))
        stages["total"].append((w2 - w0, c2 - c0))
    duration = flight.track.t_s[-1] - flight.track.t_s[0]
    print(f"{args.log.name}: {duration / 60:.1f} min of flight, {len(flight.track)} track samples, "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    print("| stage | wall median (s) | CPU median (s) |\n|---|---|---|")
    for name, runs in stages.items():
        print(f"| {name} | {statistics.median(w for w, _ in runs):.2f} | {statistics.median(c for _, c in runs):.2f} |")
    return 0


def run_sim(args: argparse.Namespace) -> int:
    from harness.sim import bench

    bench.main()
    return 0


def _machine() -> str:
    return f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"


def run_dubins(args: argparse.Namespace) -> int:
    rng = np.random.default_rng(0)
    n = args.size
    a = np.column_stack([rng.uniform(-1000, 1000, (n, 2)), rng.uniform(0, 2 * math.pi, n)])
    b = np.column_stack([rng.uniform(-1000, 1000, (n, 2)), rng.uniform(0, 2 * math.pi, n)])
    times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        length_matrix(a, b, 85.0)
        times.append(time.perf_counter() - t0)
    small = np.column_stack([rng.uniform(-500, 500, (45, 2)), rng.uniform(0, 2 * math.pi, 45)])
    t0 = time.perf_counter()
    for _ in range(200):
        length_matrix(small, small, 85.0)
    per_small = (time.perf_counter() - t0) / 200
    print(_machine())
    print("| measurement | result |\n|---|---|")
    print(f"| {n}×{n} Dubins length matrix, median of {args.repeats} | {statistics.median(times) * 1e3:.0f} ms "
          f"= {n * n / statistics.median(times) / 1e6:.2f} M pairs/s |")
    print(f"| 45×45 matrix (one scenario-3 GTSP) | {per_small * 1e6:.0f} µs "
          f"= {45 * 45 / per_small / 1e6:.2f} M pairs/s |")
    return 0


def run_planning(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    print(_machine())
    print("| scenario | search | step | length [m] | combinations solved | time [s] (median) |")
    print("|---|---|---|---|---|---|")
    for strips, search, step in itertools.product(args.strips, args.search, args.heading_step):
        times, plan = [], None
        options = SolverOptions(optimize_strips=strips == "optimized")
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            plan = plan_scenario(scenario, args.no_reentry, search, step, options=options)
            times.append(time.perf_counter() - t0)
        assert plan is not None
        s = plan.search
        solved = f"{s['solved']} of {s['combinations']}" + (f" + {s['offset_polish_solved']} offsets"
                                                            if "offset_polish_solved" in s else "")
        label = scenario.name + (" no-reentry" if args.no_reentry else "") + (" optimize-strips" if
                                                                              options.optimize_strips else "")
        print(f"| {label} | {s['method']} | {step:g}° | "
              f"{plan.total_length_m:.1f} | {solved} | {statistics.median(times):.1f} |", flush=True)
    return 0


def run_strips(args: argparse.Namespace) -> int:
    """Median time of one region's segments for one heading: the thesis's, and the optimised layout (its
    offset search, computed once per region and heading and cached) plus its placed segments."""
    from planner.segments import region_segments
    from planner.strips import StripSettings, layout, placed_segments

    scenario = load_scenario(args.scenario)
    f = scenario.footprint_m
    settings = StripSettings.for_footprint(f)
    cases = [(r.vertices, math.radians(h)) for r in scenario.regions for h in np.arange(0.0, 180.0, args.heading_step)]
    jobs = {
        "thesis's segments (centred, prolonged)": lambda v, h: region_segments(0, v, h, f),
        "offset search (once per region and heading)": lambda v, h: layout(v, h, f, settings),
        "placed, trimmed segments (every combination)": lambda v, h: placed_segments(
            0, v, h, f, layout(v, h, f, settings, fraction=0.5), settings),
    }
    print(_machine())
    print(f"{scenario.name}: {len(cases)} region × heading cases, median of {args.repeats}")
    print("| step | ms per region and heading (median) |\n|---|---|")
    for name, job in jobs.items():
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            for v, h in cases:
                job(v, h)
            times.append((time.perf_counter() - t0) / len(cases))
        print(f"| {name} | {statistics.median(times) * 1e3:.2f} |", flush=True)
    return 0


def scale_scenario(segments: int, regions: int, footprint_m: float = 75.0) -> dict:
    """`regions` squares of `segments` footprints a side in a row 200 m apart, start and end below the first."""
    side = segments * footprint_m
    squares = [[[x, 0.0], [x + side, 0.0], [x + side, side], [x, side]]
               for x in (i * (side + 200.0) for i in range(regions))]
    return {
        "name": f"scale-{segments}x{regions}", "origin": {"lat_deg": 50.0, "lon_deg": 14.0},
        "start": {"enu_m": [-300.0, -300.0], "heading_deg": 90.0},
        "end": {"enu_m": [-300.0, -400.0], "heading_deg": 270.0},
        "altitude_agl_m": 100.0, "footprint_m": footprint_m,
        "regions": [{"name": f"square {i + 1}", "enu_m": sq} for i, sq in enumerate(squares)],
    }


def run_planning_scale(args: argparse.Namespace) -> int:
    """Each case is `harness plan` in a child process (no plan cache): wall and CPU time, the child's peak
    RSS, and its one-line refusal or its timeout."""
    import json
    import subprocess
    import sys
    import tempfile

    print(_machine())
    print("| segments per region | regions | step | result | length [m] | above its lower bound | wall [s] | CPU [s] "
          "| peak RSS [MB] |")
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for step, segments, regions in itertools.product(args.heading_step, args.segments, args.regions):
            path = os.path.join(tmp, f"scale-{segments}x{regions}.json")
            out = os.path.join(tmp, "plan.json")
            with open(path, "w") as f:
                json.dump(scale_scenario(segments, regions), f)
            peak_file = os.path.join(tmp, "peak")
            cmd = [sys.executable, "-c", _PEAK_CHILD, "plan", path, "--heading-step", f"{step:g}",
                   "--no-plan-cache", "--out", out]
            t0 = time.perf_counter()
            proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                                    env={**os.environ, "HARNESS_PEAK_FILE": peak_file}, start_new_session=True)
            try:
                _, err = proc.communicate(timeout=args.timeout)
                result = "planned" if proc.returncode == 0 else err.strip().splitlines()[-1]
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)  # the child and its planning workers, which hold its stderr
                proc.communicate()
                result = f"stopped after {args.timeout:g} s"
            wall = time.perf_counter() - t0
            peak = cpu = "—"
            if os.path.exists(peak_file):
                with open(peak_file) as f:
                    kb, seconds = f.read().split()
                peak, cpu = f"{int(kb) / 1024:.0f}", f"{float(seconds):.1f}"
                os.remove(peak_file)
            length = above = "—"
            if proc.returncode == 0:
                with open(out) as f:
                    plan = json.load(f)
                length, search = f"{plan['total_length_m']:.0f}", plan["search"]
                result = f"planned ({search['method']})"
                if "lower_bound_m" in search:
                    above = f"{plan['total_length_m'] / search['lower_bound_m'] - 1.0:.2%}"
                elif search.get("proven_optimal"):
                    above = "— (≤ the grid's optimum)"
            print(f"| {segments} | {regions} | {step:g}° | {result} | {length} | {above} | {wall:.1f} | {cpu} | "
                  f"{peak} |", flush=True)
    return 0


_PEAK_CHILD = """
import os, resource, sys
from harness.cli import main
try:
    code = main(sys.argv[1:])
finally:
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime
    with open(os.environ["HARNESS_PEAK_FILE"], "w") as f:
        f.write(f"{max(me.ru_maxrss, kids.ru_maxrss)} {cpu}")
sys.exit(code)
"""
"""`harness plan` in a child that records its peak RSS (its own or its workers', kB) and CPU seconds on the way
out."""


def _lkh_instances(args: argparse.Namespace) -> tuple[str, list[tuple[Problem, tuple[float, ...]]]]:
    """The (problem, headings) pairs `bench lkh` solves: a heading grid, or the experiments' sweep points."""
    from dataclasses import replace

    from harness.experiments.chapter5 import two_squares

    options = SolverOptions()
    if args.scenario in ("distance-sweep", "radius-sweep"):
        if args.scenario == "distance-sweep":
            scenarios = [two_squares(x) for x in np.arange(50.0, 400.0 + 1e-9, 5.0)]
        else:
            scenarios = [replace(two_squares(250.0), turn_radius_m=r) for r in np.arange(1.0, 150.0 + 1e-9, 1.0)]
        pairs = [(0.0, 0.0), (math.pi / 2, math.pi / 2)]
        return args.scenario, [(Problem.from_scenario(s, args.no_reentry, options), h)
                               for s in scenarios for h in pairs]
    if args.scenario.startswith("two-squares@"):
        scenario = two_squares(float(args.scenario.split("@", 1)[1]))
    else:
        scenario = load_scenario(args.scenario)
    problem = Problem.from_scenario(scenario, args.no_reentry, options)
    grid = [math.radians(h) for h in range(0, 180, args.heading_step)]
    combos = itertools.product(grid, repeat=len(scenario.regions))
    limit = args.max_segments or (17 if args.exact == "held-karp" else math.inf)
    return f"{scenario.name}, {args.heading_step}° grid", [
        (problem, c) for c in combos if problem.instance(c)[0].clusters <= limit]


def run_lkh(args: argparse.Namespace) -> int:
    from planner.ilp import solve_ilp

    name, cases = _lkh_instances(args)
    instances = [(problem, headings, *problem.instance(headings)) for problem, headings in cases]
    t0 = time.perf_counter()
    if args.exact == "ilp":
        results = [solve_ilp(d, i.cluster_region, args.no_reentry, 120.0,
                             solve_lkh(d, i.cluster_region, args.no_reentry)) for _, _, i, d in instances]
        keep = [k for k, r in enumerate(results) if r.proven_optimal]
        instances = [instances[k] for k in keep]
        exact = np.array([results[k].tour.turn_length for k in keep])
    else:
        exact = np.array([solve_exact(d, i.cluster_region, args.no_reentry).turn_length for _, _, i, d in instances])
    exact_ms = (time.perf_counter() - t0) / len(instances) * 1e3
    coverage = np.array([i.segment_lengths.sum() for _, _, i, _ in instances])
    sizes = [i.clusters for _, _, i, _ in instances]
    print(_machine())
    print(f"{name}{' no-reentry' if args.no_reentry else ''}: {len(instances)} instances "
          f"({min(sizes)}-{max(sizes)} segments); {args.exact} {exact_ms:.0f} ms each"
          f"{', proven optima only' if args.exact == 'ilp' else ''}")
    print("| setting | ms per GTSP (median) | misses | worst miss [m] | worst miss [% of path] |\n"
          "|---|---|---|---|---|")
    for setting in args.settings:
        solve = _lkh_setting(setting, args.no_reentry)
        got, ms = [], []
        for problem, headings, inst, d in instances:
            t0 = time.perf_counter()
            got.append(solve(problem, headings, inst.cluster_region, d))
            ms.append((time.perf_counter() - t0) * 1e3)
        gap = np.array(got) - exact
        print(f"| {setting} | {statistics.median(ms):.1f} | {int((gap > 1e-3).sum())} of {len(instances)} | "
              f"{gap.max():.1f} | {100 * (gap / (exact + coverage)).max():.3f} |", flush=True)
    return 0


def _lkh_setting(setting: str, no_reentry: bool) -> Callable[[Problem, tuple[float, ...], np.ndarray, np.ndarray],
                                                               float]:
    """A `--settings` entry as a function giving the turning length of one instance."""
    if setting == "planner":
        return lambda problem, headings, _, __: evaluate(problem, [headings], 1, final=True)[0][1].turn_length
    formulation, runs, trials, *rest = setting.split(":")
    if formulation not in FORMULATIONS or rest not in ([], ["lkh-defaults"]):
        raise SystemExit(f"unknown setting {setting}; expected FORMULATION:RUNS:MAX_TRIALS[:lkh-defaults] or planner")
    return lambda _, __, region, d: solve_lkh(d, region, no_reentry, formulation, int(runs), int(trials) or len(d) + 1,
                                              lkh_defaults=bool(rest)).turn_length
