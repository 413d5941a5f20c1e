"""Cold and warm build time of the contact wrench set against contacts, sides and surface kind.

Prints a Markdown table: facets, whether the set is exact or an inner set certified within the
stated accuracy (with the worst shortfall measured against a contact-force LP along random
rays), and cold (a new stance every call) and warm (the same stance again: the cache) build
times, median and p99, in milliseconds and as ratios to a fixed job timed next to each row
(the machine is shared: ratios move less than times).

The first rows are the base evaluator's stances: (a) G1 on two soles (flat, and one sole 15 cm
higher), (b) spot-arm with its front pair on a 15 cm step, (c) spot-arm on a 15 deg slope, (d)
three of spot-arm's feet (flat, and on the step), each with a minimum force per contact.

Run from the repository root: ``python benchmarks/bench_contact_sets.py [--quick] [--stances]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

# this checkout's package and the LP beside its tests, whatever is installed
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np
from scipy.spatial import ConvexHull
from tqdm import tqdm

from steadyarm.stabilizer.contact_surfaces import (
    ContactSurface,
    PointContact,
    SoleContact,
    SphereContact,
    slope_normal,
)
from steadyarm.stabilizer.contact_wrench_set import ContactWrenchSet
from tests.stabilizer.contact_lp import ray_limit

SLOPE = np.radians(15.0)
RISE = 0.15  # one pair of feet (one sole) this much higher [m]
FRICTION = 0.6
F_MIN_FOOT = 15.0  # [N]
F_MIN_SOLE = 20.0  # [N]
LOAD = np.array([0.0, 0.0, 600.0, 0.0, 0.0, 0.0])  # standing load the rays start from
COLD_BUDGET_S = 3.0
MAX_SAMPLES = 100


@dataclass(frozen=True)
class Case:
    """One row: surface kind, terrain, number of contacts, pyramid sides, stance maker."""

    kind: str
    terrain: str
    n: int
    sides: int
    make: Callable[[float], list[ContactSurface]]  # jitter [m] -> contacts


def ground_height(x: np.ndarray, terrain: str) -> np.ndarray:
    """Ground under x (world) relative to the reference, for a slope rising towards -x."""
    z0 = -0.45
    return z0 - np.tan(SLOPE) * x if terrain == "slope 15 deg" else np.full_like(x, z0)


def feet_xy(n: int) -> np.ndarray:
    angles = 2.0 * np.pi * (np.arange(n) + 0.5) / n
    return np.stack([0.35 * np.cos(angles), 0.2 * np.sin(angles)], axis=1)


def point_like(kind: str, terrain: str, n: int) -> Callable[[float], list[ContactSurface]]:
    def make(jitter: float) -> list[ContactSurface]:
        xy = feet_xy(n) + jitter
        z = ground_height(xy[:, 0], terrain)
        if terrain == "pair 15 cm higher":
            z[np.argsort(-xy[:, 0])[:2]] += RISE  # the front pair on a step
        normal = slope_normal(SLOPE) if terrain == "slope 15 deg" else slope_normal(0.0)
        out: list[ContactSurface] = []
        for i, (p_xy, p_z) in enumerate(zip(xy, z, strict=True)):
            p = np.r_[p_xy, p_z]
            if kind == "points":
                out.append(PointContact(position=p, normal=normal, friction=FRICTION,
                                        min_normal_force=F_MIN_FOOT, name=f"foot{i}"))  # fmt: skip
            else:
                out.append(SphereContact(centre_position=p + 0.03 * normal, radius=0.03,
                                         normal=normal, friction=FRICTION,
                                         min_normal_force=F_MIN_FOOT, name=f"foot{i}"))  # fmt: skip
        return out

    return make


def soles(terrain: str) -> Callable[[float], list[ContactSurface]]:
    """G1-like: two 0.2 x 0.07 m soles, centres 0.2 m apart."""
    a = SLOPE if terrain == "slope 15 deg" else 0.0
    R = np.array([[np.cos(a), 0.0, np.sin(a)], [0.0, 1.0, 0.0], [-np.sin(a), 0.0, np.cos(a)]])

    def make(jitter: float) -> list[ContactSurface]:
        out: list[ContactSurface] = []
        for y, name in ((0.1, "left_sole"), (-0.1, "right_sole")):
            x = 0.02 + jitter
            z = float(ground_height(np.array([x]), terrain)[0]) - 0.25
            if terrain == "pair 15 cm higher" and y > 0:
                z += RISE
            out.append(SoleContact(centre_position=np.array([x, y, z]), rotation=R, length=0.2,
                                   width=0.07, friction=FRICTION,
                                   min_normal_force=F_MIN_SOLE, name=name))  # fmt: skip
        return out

    return make


def spot_arm() -> Callable[[float], list[ContactSurface]]:
    """spot-arm's standing pose, feet as the base evaluator sees them (flat, about their mean)."""
    from steadyarm import load_robot

    robot = load_robot("spot-arm")
    feet = np.array(robot.evaluate(robot.pose()).foot_points, dtype=float)
    feet[:, 2] = feet[:, 2].mean()
    feet -= feet.mean(axis=0)

    def make(jitter: float) -> list[ContactSurface]:
        return [
            PointContact(position=p + jitter, friction=FRICTION, min_normal_force=F_MIN_FOOT)
            for p in feet
        ]

    return make


def spot_arm_stance(terrain: str, n: int = 4) -> Callable[[float], list[ContactSurface]]:
    """spot-arm's standing feet (about their mean) on ``terrain``, the first ``n`` of them.

    "step 15 cm": the front pair 15 cm higher, every normal world z; "slope 15 deg": every foot
    on one plane tilted 15 deg about y through the feet's mean, normals along its normal.
    """
    from steadyarm import load_robot

    robot = load_robot("spot-arm")
    feet = np.array(robot.evaluate(robot.pose()).foot_points, dtype=float)
    feet[:, 2] = feet[:, 2].mean()
    feet -= feet.mean(axis=0)
    feet[:, 2] -= 0.45
    normal = slope_normal(0.0)
    if terrain == "step 15 cm":
        feet[np.argsort(-feet[:, 0])[:2], 2] += RISE
    elif terrain == "slope 15 deg":
        c, s = np.cos(SLOPE), np.sin(SLOPE)
        R = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
        feet = feet @ R.T
        normal = R @ normal
    feet = feet[:n]

    def make(jitter: float) -> list[ContactSurface]:
        return [
            PointContact(
                position=p + jitter,
                normal=normal,
                friction=FRICTION,
                min_normal_force=F_MIN_FOOT,
                name=f"foot{i}",
            )
            for i, p in enumerate(feet)
        ]

    return make


def stance_cases(quick: bool) -> list[Case]:
    """The base evaluator's stances: (a) G1 on two soles, (b) a step, (c) a slope, (d) 3 feet."""
    out = []
    for k in [8] if quick else [4, 8, 16]:
        out.append(Case("(a) G1 two soles", "flat", 2, k, soles("flat")))
        out.append(Case("(a) G1 two soles", "one sole 15 cm higher", 2, k,
                        soles("pair 15 cm higher")))  # fmt: skip
        out.append(Case("(b) spot-arm", "step 15 cm", 4, k, spot_arm_stance("step 15 cm")))
        out.append(Case("(c) spot-arm", "slope 15 deg", 4, k, spot_arm_stance("slope 15 deg")))
        out.append(Case("(d) spot-arm 3 feet", "flat", 3, k, spot_arm_stance("flat", 3)))
        out.append(Case("(d) spot-arm 3 feet", "step 15 cm", 3, k,
                        spot_arm_stance("step 15 cm", 3)))  # fmt: skip
    return out


def cases(quick: bool, stances_only: bool = False) -> list[Case]:
    out = [Case("spot-arm stance", "flat", 4, 8, spot_arm()), *stance_cases(quick)]
    if stances_only:
        return out
    terrains = ["flat", "slope 15 deg", "pair 15 cm higher"]
    sides = [8] if quick else [4, 8, 16]
    for k in sides:
        for terrain in terrains:
            out.append(Case("soles", terrain, 2, k, soles(terrain)))
    for k in sides:
        for n in range(3, 9) if not quick else (3, 4, 6):
            if k == 16 and n > 5:
                continue  # minutes per build: see the report
            out.append(Case("points", "flat", n, k, point_like("points", "flat", n)))
        for terrain in terrains[1:]:
            for n in (3, 4, 6) if k < 16 else (4,):
                out.append(Case("points", terrain, n, k, point_like("points", terrain, n)))
        for terrain in terrains:
            out.append(Case("spheres", terrain, 4, k, point_like("spheres", terrain, 4)))
    return out


def reference_job() -> float:
    """Median time of a fixed job: the hull of 300 fixed points in 4-D [s]."""
    pts = np.random.default_rng(0).normal(size=(300, 4))
    times = []
    for _ in range(15):
        t0 = time.perf_counter()
        ConvexHull(pts)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def lp_worst_shortfall(cws: ContactWrenchSet, contacts: list[ContactSurface], sides: int) -> float:
    """Largest 1 - (set's ray limit) / (LP's) over 24 random rays from the standing load.

    The load is :data:`LOAD`'s force over the centroid of the contact points (inside the
    support polygon however many feet stand).
    """
    centroid = np.vstack([c.contact_points() for c in contacts]).mean(axis=0)
    load = LOAD.copy()
    load[3:] = np.cross(centroid, LOAD[:3])
    rng = np.random.default_rng(1)
    worst = 0.0
    for d in rng.normal(size=(24, 6)) * np.array([1, 1, 1, 0.3, 0.3, 0.3]):
        lp = ray_limit(contacts, sides, load, d)
        rate = cws.H @ d
        pos = rate > 1e-12
        got = np.min((cws.h - cws.H @ load)[pos] / rate[pos]) if np.any(pos) else np.inf
        if np.isfinite(lp) and lp > 0:
            worst = max(worst, 1.0 - got / lp)
    return worst


def run(case: Case) -> dict[str, object]:
    ref = reference_job()
    cold: list[float] = []
    started = time.perf_counter()
    rep = 0
    while len(cold) < MAX_SAMPLES and (
        time.perf_counter() - started < COLD_BUDGET_S or len(cold) < 5
    ):
        contacts = case.make(1e-5 * (rep + 1))  # a new stance every call: no cache hit
        rep += 1
        t0 = time.perf_counter()
        cws = ContactWrenchSet.from_contacts(contacts, sides=case.sides)
        cold.append(time.perf_counter() - t0)
        if cold[-1] > 20.0:
            break  # one sample is all this row gets
    warm = []
    for _ in range(200):
        t0 = time.perf_counter()
        ContactWrenchSet.from_contacts(contacts, sides=case.sides)
        warm.append(time.perf_counter() - t0)
    return {
        "cws": cws, "contacts": contacts, "ref": ref,
        "cold": np.array(cold), "warm": np.array(warm),
    }  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="k 8 only and fewer contacts")
    parser.add_argument(
        "--stances", action="store_true", help="only the base evaluator's stances (a)-(d)"
    )
    args = parser.parse_args()
    rows = []
    for case in tqdm(cases(args.quick, args.stances), desc="contact sets", unit="case"):
        r = run(case)
        cws: ContactWrenchSet = r["cws"]  # type: ignore[assignment]
        cold: np.ndarray = r["cold"]  # type: ignore[assignment]
        warm: np.ndarray = r["warm"]  # type: ignore[assignment]
        ref = float(r["ref"])  # type: ignore[arg-type]
        lp = lp_worst_shortfall(cws, r["contacts"], case.sides)  # type: ignore[arg-type]
        kind = "exact" if cws.exact else f"inner, cert. {100 * cws.shortfall:.2f} %"
        med, p99 = np.median(cold), np.percentile(cold, 99)
        rows.append(
            f"| {case.kind} | {case.terrain} | {case.n} | {case.sides} | {len(cws.H)} | {kind} "
            f"| {100 * max(lp, 0.0):.2f} % | {1e3 * med:.1f} | {1e3 * p99:.1f} | {len(cold)} "
            f"| {1e6 * np.median(warm):.0f} | {1e6 * np.percentile(warm, 99):.0f} "
            f"| {med / ref:.1f} | {p99 / ref:.1f} | {1e3 * ref:.2f} |"
        )
    print(
        "| kind | terrain | contacts | k | facets | set | LP worst shortfall | cold median [ms] "
        "| cold p99 [ms] | cold samples | warm median [us] | warm p99 [us] "
        "| cold median / ref | cold p99 / ref | ref [ms] |"
    )
    print("|" + "---|" * 15)
    for row in rows:
        print(row)
    print(
        "\nref: median of 15 runs of a fixed job (Qhull of 300 fixed points in 4-D), timed "
        "before each row. LP worst shortfall: 24 random rays from a 600 N standing load over "
        "the contacts' centroid."
    )


if __name__ == "__main__":
    main()
