"""Where a sweep's runs execute: local processes (default) or a Ray cluster, one JSON line each.

Each finished run is appended to the JSON-lines file at once (one :func:`~steadyarm.sim.sweep.
run_one` record per line), so an interrupted sweep keeps what it did; run again with the same
file, it skips the indices already there (records of another seed or scenario are refused).
Results do not depend on where a run executes: each draw is a function of ``(seed, index)``.

Ray (``pip install steadyarm[ray]``) is imported only for ``ray_address``: ``"auto"`` joins the
running cluster, ``"local"`` starts one in this process, anything else is a cluster address.
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from steadyarm.errors import ConfigError
from steadyarm.sim.sweep import SCHEMA, SweepSpec, draw, run_one


def read_records(path: Path | None, spec: SweepSpec) -> dict[int, dict[str, Any]]:
    """The records already in ``path`` (none when it is missing), by index.

    Raises:
        ConfigError: A line is not a sweep record of this seed and scenario.
    """
    if path is None or not path.is_file():
        return {}
    out: dict[int, dict[str, Any]] = {}
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
        except json.JSONDecodeError as e:
            raise ConfigError(f"{path}:{n}", line[:40], f"a JSON sweep record ({e})") from e
        if rec.get("schema") != SCHEMA or rec.get("seed") != spec.seed:
            raise ConfigError(
                f"{path}:{n}", rec.get("seed"), f"a {SCHEMA} record of seed {spec.seed}"
            )
        index = int(rec["index"])
        if rec.get("params") != draw(spec, index):
            raise ConfigError(
                f"{path}:{n}", rec.get("params"), "a record of this sweep's --vary and --told"
            )
        out[index] = rec
    return out


def _local(spec: SweepSpec, todo: list[int], workers: int) -> Iterator[dict[str, Any]]:
    if workers <= 1:
        for i in todo:
            yield run_one(spec, i)
        return
    with cf.ProcessPoolExecutor(workers) as pool:
        futures = [pool.submit(run_one, spec, i) for i in todo]
        for f in cf.as_completed(futures):
            yield f.result()


def _ray(spec: SweepSpec, todo: list[int], address: str) -> Iterator[dict[str, Any]]:
    try:
        import ray
    except ImportError as e:
        raise ConfigError("ray", address, "Ray installed (pip install steadyarm[ray])") from e
    started = False
    if not ray.is_initialized():
        if address == "local":
            ray.init(include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=address, include_dashboard=False, log_to_driver=False)
        started = True
    try:
        remote = ray.remote(run_one)
        pending = [remote.remote(spec, i) for i in todo]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            yield ray.get(done[0])
    finally:
        if started:
            ray.shutdown()


def run_sweep(
    spec: SweepSpec,
    json_path: Path | None = None,
    *,
    workers: int | None = None,
    ray_address: str | None = None,
    progress: bool = True,
    on_record: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Run the sweep's draws not yet in ``json_path``, appending each as it finishes.

    Args:
        spec: The sweep.
        json_path: JSON-lines file of records (read to resume, appended to); None keeps them
            in memory only.
        workers: Local processes (default: the CPU count); ignored with ``ray_address``.
        ray_address: Run on Ray (``"auto"``, ``"local"`` or a cluster address).
        progress: Show a progress bar.
        on_record: Called with each new record as it arrives.

    Returns:
        Every record of indices 0 .. runs - 1, by index.
    """
    have = read_records(json_path, spec)
    todo = [i for i in range(spec.runs) if i not in have]
    if ray_address is not None:
        stream = _ray(spec, todo, ray_address)
    else:
        stream = _local(spec, todo, workers or os.cpu_count() or 1)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=spec.runs, initial=spec.runs - len(todo), desc="sweep", unit="run")
    try:
        for rec in stream:
            have[int(rec["index"])] = rec
            if json_path is not None:
                with json_path.open("a") as f:
                    f.write(json.dumps(rec) + "\n")
            if on_record is not None:
                on_record(rec)
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return [have[i] for i in range(spec.runs)]
