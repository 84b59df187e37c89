"""The Ray engine: the local engine's flight function (`fly_spec`) as Ray tasks of one CPU each, on a local
Ray instance (`workers` CPUs) or an existing cluster (`address`). Every node needs this project installed
(`pip install -e '.[ray]'`) and `out_dir` is written on the node that flies: use a shared folder on a cluster
(the rows come back through Ray either way)."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from pathlib import Path

from harness.campaign.flight import failed_row, fly_spec
from harness.campaign.row import Row
from harness.campaign.spec import FlightSpec
from harness.mission.source import FlyableMission
from planner.errors import InputError

INSTALL_HINT = "--engine ray needs Ray: pip install -e '.[ray]' (or pip install 'ray>=2.9')"
POLL_S = 0.5
CANCEL_GRACE_S = 15.0
INIT_ATTEMPTS = 3


def import_ray():
    try:
        import ray
    except ImportError:
        raise InputError(INSTALL_HINT) from None
    return ray


def _init(ray, address: str | None, workers: int | None) -> None:
    """Join the cluster, or start a local instance: Ray gives its raylet 30 s to start, which a loaded machine
    can miss, so a local start is tried INIT_ATTEMPTS times."""
    if ray.is_initialized():
        return
    for attempt in range(1, INIT_ATTEMPTS + 1):
        try:
            if address:
                ray.init(address=address, log_to_driver=False)
            else:
                ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
            return
        except Exception as exc:  # Ray raises a bare Exception when its node does not come up
            ray.shutdown()
            if address or attempt == INIT_ATTEMPTS:
                where = f"the Ray cluster at {address}" if address else "a local Ray instance"
                raise InputError(f"could not start or join {where}: {exc}") from None


def _task(spec: FlightSpec, planned: FlyableMission, out_dir: str, px4_build: str | None) -> dict:
    try:
        row = fly_spec(spec, planned, Path(out_dir), Path(px4_build) if px4_build else None)
    except KeyboardInterrupt:  # ray.cancel: the flight has stopped its SITL and closed its log
        row = failed_row(spec, planned, "stopped by the campaign")
    except Exception as exc:  # one flight's failure is its row, never the campaign's end
        row = failed_row(spec, planned, f"{type(exc).__name__}: {exc}")
    return row.to_dict()


def run_ray(specs: Iterable[FlightSpec], plans: dict[str, FlyableMission], out_dir: Path, workers: int | None,
            wall_timeout_s: float, on_row: Callable[[Row], None], address: str | None = None,
            px4_build: Path | None = None) -> None:
    """Fly `specs` as Ray tasks; at most `workers` in flight (None: as many as the cluster has CPUs)."""
    ray = import_ray()
    _init(ray, address, workers)
    cap = workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
    task = ray.remote(num_cpus=1, max_retries=0)(_task)
    plan_refs = {name: ray.put(p) for name, p in plans.items()}
    pending = list(specs)
    running: dict = {}
    try:
        while pending or running:
            while pending and len(running) < cap:
                spec = pending.pop(0)
                ref = task.remote(spec, plan_refs[spec.scenario], str(out_dir), str(px4_build) if px4_build else None)
                running[ref] = [spec, time.monotonic(), None]
            done, _ = ray.wait(list(running), num_returns=1, timeout=POLL_S)
            for ref in done:
                spec, _, cancelled = running.pop(ref)
                planned = plans[spec.scenario]
                try:
                    row = Row.from_dict(ray.get(ref))
                except (ray.exceptions.RayError, ray.exceptions.TaskCancelledError) as exc:
                    row = failed_row(spec, planned, f"Ray task failed: {type(exc).__name__}")
                if cancelled is not None:
                    row = failed_row(spec, planned, f"wall-time guard: the flight took longer than "
                                                    f"{wall_timeout_s:g} s of wall time")
                on_row(row)
            now = time.monotonic()
            for ref, entry in running.items():
                spec, started, cancelled = entry
                if cancelled is None and now - started > wall_timeout_s:
                    ray.cancel(ref)
                    entry[2] = now
                elif cancelled is not None and now - cancelled > CANCEL_GRACE_S:
                    ray.cancel(ref, force=True)
    finally:
        for ref in running:
            ray.cancel(ref)
        if not address:
            ray.shutdown()
