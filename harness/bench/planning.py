"""The planner's benchmarks: Dubins matrix throughput, planning time and length per search, planning's growth
with the field size, the strip layouts' cost, and LKH against an exact solver. Each yields its table's lines as
they are measured."""

from __future__ import annotations

import itertools
import json
import math
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import replace

import numpy as np

from harness.bench import machine
from planner.dubins import length_matrix
from planner.gtsp import FORMULATIONS, solve_exact, solve_lkh
from planner.plan import plan_scenario
from planner.scenario import Scenario, load_scenario
from planner.search import Problem, SolverOptions, evaluate


def dubins(size: int, repeats: int) -> Iterator[str]:
    """A `size`×`size` Dubins length matrix (median of `repeats`) and the 45×45 matrix of one scenario-3 GTSP."""
    rng = np.random.default_rng(0)
    n = size
    a = np.column_stack([rng.uniform(-1000, 1000, (n, 2)), rng.uniform(0, 2 * math.pi, n)])
    b = np.column_stack([rng.uniform(-1000, 1000, (n, 2)), rng.uniform(0, 2 * math.pi, n)])
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        length_matrix(a, b, 85.0)
        times.append(time.perf_counter() - t0)
    small = np.column_stack([rng.uniform(-500, 500, (45, 2)), rng.uniform(0, 2 * math.pi, 45)])
    t0 = time.perf_counter()
    for _ in range(200):
        length_matrix(small, small, 85.0)
    per_small = (time.perf_counter() - t0) / 200
    yield machine()
    yield "| measurement | result |\n|---|---|"
    yield (f"| {n}×{n} Dubins length matrix, median of {repeats} | {statistics.median(times) * 1e3:.0f} ms "
           f"= {n * n / statistics.median(times) / 1e6:.2f} M pairs/s |")
    yield (f"| 45×45 matrix (one scenario-3 GTSP) | {per_small * 1e6:.0f} µs "
           f"= {45 * 45 / per_small / 1e6:.2f} M pairs/s |")


def planning(scenario: Scenario, searches: Sequence[str], steps_deg: Sequence[float], strips: Sequence[str],
             no_reentry: bool, repeats: int) -> Iterator[str]:
    """`plan_scenario` per strip layout ("thesis" or "optimized"), search and heading step: length, combinations
    solved and the median time."""
    yield machine()
    yield "| scenario | search | step | length [m] | combinations solved | time [s] (median) |"
    yield "|---|---|---|---|---|---|"
    for layout, search, step in itertools.product(strips, searches, steps_deg):
        times, plan = [], None
        options = SolverOptions(optimize_strips=layout == "optimized")
        for _ in range(repeats):
            t0 = time.perf_counter()
            plan = plan_scenario(scenario, no_reentry, search, step, options=options)
            times.append(time.perf_counter() - t0)
        assert plan is not None
        s = plan.search
        solved = f"{s['solved']} of {s['combinations']}" + (f" + {s['offset_polish_solved']} offsets"
                                                            if "offset_polish_solved" in s else "")
        label = scenario.name + (" no-reentry" if no_reentry else "") + (" optimize-strips" if
                                                                         options.optimize_strips else "")
        yield (f"| {label} | {s['method']} | {step:g}° | "
               f"{plan.total_length_m:.1f} | {solved} | {statistics.median(times):.1f} |")


def strips(scenario: Scenario, heading_step_deg: float, repeats: int) -> Iterator[str]:
    """Median time of one region's segments for one heading: the thesis's, and the optimised layout (its
    offset search, computed once per region and heading and cached) plus its placed segments."""
    from planner.segments import region_segments
    from planner.strips import StripSettings, layout, placed_segments

    f = scenario.footprint_m
    settings = StripSettings.for_footprint(f)
    cases = [(r.vertices, math.radians(h)) for r in scenario.regions for h in np.arange(0.0, 180.0, heading_step_deg)]
    jobs = {
        "thesis's segments (centred, prolonged)": lambda v, h: region_segments(0, v, h, f),
        "offset search (once per region and heading)": lambda v, h: layout(v, h, f, settings),
        "placed, trimmed segments (every combination)": lambda v, h: placed_segments(
            0, v, h, f, layout(v, h, f, settings, fraction=0.5), settings),
    }
    yield machine()
    yield f"{scenario.name}: {len(cases)} region × heading cases, median of {repeats}"
    yield "| step | ms per region and heading (median) |\n|---|---|"
    for name, job in jobs.items():
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            for v, h in cases:
                job(v, h)
            times.append((time.perf_counter() - t0) / len(cases))
        yield f"| {name} | {statistics.median(times) * 1e3:.2f} |"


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


def planning_scale(segments: Sequence[int], regions: Sequence[int], steps_deg: Sequence[float],
                   timeout_s: float) -> Iterator[str]:
    """Each case is `harness plan` in a child process (no plan cache): wall and CPU time, the child's peak
    RSS, and its one-line refusal or its timeout."""
    yield machine()
    yield ("| segments per region | regions | step | result | length [m] | above its lower bound | wall [s] | CPU [s] "
           "| peak RSS [MB] |")
    yield "|---|---|---|---|---|---|---|---|---|"
    with tempfile.TemporaryDirectory() as tmp:
        for step, n, k in itertools.product(steps_deg, segments, regions):
            path = os.path.join(tmp, f"scale-{n}x{k}.json")
            out = os.path.join(tmp, "plan.json")
            with open(path, "w") as f:
                json.dump(scale_scenario(n, k), f)
            peak_file = os.path.join(tmp, "peak")
            cmd = [sys.executable, "-c", _PEAK_CHILD, "plan", path, "--heading-step", f"{step:g}",
                   "--no-plan-cache", "--out", out]
            t0 = time.perf_counter()
            proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                                    env={**os.environ, "HARNESS_PEAK_FILE": peak_file}, start_new_session=True)
            try:
                _, err = proc.communicate(timeout=timeout_s)
                result = "planned" if proc.returncode == 0 else err.strip().splitlines()[-1]
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)  # the child and its planning workers, which hold its stderr
                proc.communicate()
                result = f"stopped after {timeout_s:g} s"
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
            yield f"| {n} | {k} | {step:g}° | {result} | {length} | {above} | {wall:.1f} | {cpu} | {peak} |"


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


def lkh_instances(scenario: str, no_reentry: bool, heading_step_deg: int, exact: str,
                  max_segments: int | None) -> tuple[str, list[tuple[Problem, tuple[float, ...]]]]:
    """The (problem, headings) pairs `bench lkh` solves: a scenario's heading grid (two-squares@D: the
    experiments' layout D m apart), or the experiments' sweep points (distance-sweep, radius-sweep)."""
    from harness.experiments.chapter5 import two_squares

    options = SolverOptions()
    if scenario in ("distance-sweep", "radius-sweep"):
        if scenario == "distance-sweep":
            scenarios = [two_squares(x) for x in np.arange(50.0, 400.0 + 1e-9, 5.0)]
        else:
            scenarios = [replace(two_squares(250.0), turn_radius_m=r) for r in np.arange(1.0, 150.0 + 1e-9, 1.0)]
        pairs = [(0.0, 0.0), (math.pi / 2, math.pi / 2)]
        return scenario, [(Problem.from_scenario(s, no_reentry, options), h) for s in scenarios for h in pairs]
    if scenario.startswith("two-squares@"):
        layout = two_squares(float(scenario.split("@", 1)[1]))
    else:
        layout = load_scenario(scenario)
    problem = Problem.from_scenario(layout, no_reentry, options)
    grid = [math.radians(h) for h in range(0, 180, heading_step_deg)]
    combos = itertools.product(grid, repeat=len(layout.regions))
    limit = max_segments or (17 if exact == "held-karp" else math.inf)
    return f"{layout.name}, {heading_step_deg}° grid", [
        (problem, c) for c in combos if problem.instance(c)[0].clusters <= limit]


def lkh(name: str, cases: list[tuple[Problem, tuple[float, ...]]], exact_solver: str, no_reentry: bool,
        settings: Sequence[str]) -> Iterator[str]:
    """Each LKH setting against the exact solver ("held-karp" or "ilp", proven optima only) on `cases`: median
    time per GTSP, how often and by how much it misses the optimum."""
    from planner.ilp import solve_ilp

    instances = [(problem, headings, *problem.instance(headings)) for problem, headings in cases]
    t0 = time.perf_counter()
    if exact_solver == "ilp":
        results = [solve_ilp(d, i.cluster_region, no_reentry, 120.0,
                             solve_lkh(d, i.cluster_region, no_reentry)) for _, _, i, d in instances]
        keep = [k for k, r in enumerate(results) if r.proven_optimal]
        instances = [instances[k] for k in keep]
        exact = np.array([results[k].tour.turn_length for k in keep])
    else:
        exact = np.array([solve_exact(d, i.cluster_region, no_reentry).turn_length for _, _, i, d in instances])
    exact_ms = (time.perf_counter() - t0) / len(instances) * 1e3
    coverage = np.array([i.segment_lengths.sum() for _, _, i, _ in instances])
    sizes = [i.clusters for _, _, i, _ in instances]
    yield machine()
    yield (f"{name}{' no-reentry' if no_reentry else ''}: {len(instances)} instances "
           f"({min(sizes)}-{max(sizes)} segments); {exact_solver} {exact_ms:.0f} ms each"
           f"{', proven optima only' if exact_solver == 'ilp' else ''}")
    yield ("| setting | ms per GTSP (median) | misses | worst miss [m] | worst miss [% of path] |\n"
           "|---|---|---|---|---|")
    for setting in settings:
        solve = _lkh_setting(setting, no_reentry)
        got, ms = [], []
        for problem, headings, inst, d in instances:
            t0 = time.perf_counter()
            got.append(solve(problem, headings, inst.cluster_region, d))
            ms.append((time.perf_counter() - t0) * 1e3)
        gap = np.array(got) - exact
        yield (f"| {setting} | {statistics.median(ms):.1f} | {int((gap > 1e-3).sum())} of {len(instances)} | "
               f"{gap.max():.1f} | {100 * (gap / (exact + coverage)).max():.3f} |")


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
