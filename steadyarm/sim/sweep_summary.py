"""What a sweep found: failure rates on and off with 95 % intervals, force used, the worst runs."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

Z95 = 1.959963984540054
"""Two-sided 95 % normal quantile."""


def wilson_interval(failures: int, runs: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial rate [-]: (low, high); (0, 1) with no runs.

    Unlike the normal approximation it stays inside [0, 1] and is not empty at 0 failures: with
    0 of 200 the 95 % interval is [0, 1.9 %].
    """
    if runs <= 0:
        return 0.0, 1.0
    p = failures / runs
    denom = 1.0 + z * z / runs
    centre = (p + z * z / (2 * runs)) / denom
    half = z * math.sqrt(p * (1 - p) / runs + z * z / (4 * runs * runs)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


@dataclass(frozen=True)
class SweepSummary:
    """The summary of sweep records.

    Attributes:
        runs: Records summarised [-].
        failed_on: Limiter-on runs that failed [-].
        failed_off: Limiter-off runs that failed [-].
        rate_on: ``failed_on / runs`` with its 95 % Wilson interval ``(rate, low, high)`` [-].
        rate_off: The same with the limiter off [-].
        force_used_median: Median sustained force / quasi-static limit of the limiter-on runs
            where the base binds the limit (NaN when none) [-].
        base_bound_runs: Limiter-on runs whose limit the base binds [-].
        worst: Indices of the limiter-on runs that failed, then of the highest tilt, at most 5.
        by_stance: Per stance choice (``params["stance"]``; ``"scenario"`` when not varied):
            ``(runs, failed_on, failed_off)`` [-].
    """

    runs: int
    failed_on: int
    failed_off: int
    rate_on: tuple[float, float, float]
    rate_off: tuple[float, float, float]
    force_used_median: float
    base_bound_runs: int
    worst: tuple[int, ...]
    by_stance: tuple[tuple[str, int, int, int], ...] = ()

    def to_json(self) -> dict[str, Any]:
        """The summary as a JSON object (NaN as null)."""
        med = self.force_used_median
        return {
            "runs": self.runs,
            "failed_on": self.failed_on,
            "failed_off": self.failed_off,
            "rate_on": list(self.rate_on),
            "rate_off": list(self.rate_off),
            "force_used_median": None if math.isnan(med) else med,
            "base_bound_runs": self.base_bound_runs,
            "worst": list(self.worst),
            "by_stance": {
                k: {"runs": n, "failed_on": a, "failed_off": b} for k, n, a, b in self.by_stance
            },
        }

    def text(self) -> str:
        """Three lines for a terminal."""

        def rate(r: tuple[float, float, float]) -> str:
            return f"{100 * r[0]:.1f} % (95 % CI {100 * r[1]:.1f}-{100 * r[2]:.1f} %)"

        worst = ", ".join(map(str, self.worst)) or "none"
        used = "n/a" if math.isnan(self.force_used_median) else f"{self.force_used_median:.2f}"
        return (
            f"{self.runs} runs: failed with the limiter {self.failed_on} ({rate(self.rate_on)}), "
            f"without {self.failed_off} ({rate(self.rate_off)})\n"
            f"force used / quasi-static limit, limiter on, where the base binds "
            f"({self.base_bound_runs} runs): median {used}\n"
            f"worst limiter-on runs (failed, then by tilt): {worst}"
            + "".join(
                f"\n  stance {k}: {n} runs, failed on {a}, off {b}" for k, n, a, b in self.by_stance
            )
        )


def summarize(records: Sequence[dict[str, Any]]) -> SweepSummary:
    """Summarise sweep records (:func:`steadyarm.sim.sweep.run_one`)."""
    n = len(records)
    on_failed = [r for r in records if r["on"]["failed"]]
    off_failed = sum(1 for r in records if r["off"]["failed"])
    base = [r["on"]["limit_fraction_used"] for r in records if r["on"]["limit_bound_by"] == "base"]
    by_tilt = sorted(records, key=lambda r: -float(r["on"]["max_tilt_deg"]))
    worst = [int(r["index"]) for r in on_failed]
    worst += [int(r["index"]) for r in by_tilt if int(r["index"]) not in worst]
    return SweepSummary(
        runs=n,
        failed_on=len(on_failed),
        failed_off=off_failed,
        rate_on=(len(on_failed) / n if n else 0.0, *wilson_interval(len(on_failed), n)),
        rate_off=(off_failed / n if n else 0.0, *wilson_interval(off_failed, n)),
        force_used_median=float(np.median(base)) if base else math.nan,
        base_bound_runs=len(base),
        worst=tuple(worst[:5]),
        by_stance=tuple(
            (k, len(rs), sum(r["on"]["failed"] for r in rs), sum(r["off"]["failed"] for r in rs))
            for k, rs in _by_stance(records).items()
        ),
    )


def _by_stance(records: Sequence[dict[str, Any]]) -> dict[str, list[dict[str, Any]]]:
    out: dict[str, list[dict[str, Any]]] = {}
    for r in records:
        out.setdefault(r.get("params", {}).get("stance") or "scenario", []).append(r)
    return dict(sorted(out.items()))
