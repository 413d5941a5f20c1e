"""Plot of a torque-limit model: support polygon and 2-D slices of the torque set (FIG. 2C)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from steadyarm.sets import ConvexSet
from steadyarm.stabilizer.torque_modeler import TorqueLimitModel


def slice_outline(
    convex: ConvexSet, center: np.ndarray, i: int, j: int, n: int = 360
) -> np.ndarray:
    """Boundary of the set's slice through ``center`` in the plane of axes i and j, (n, 2).

    Each point is where a ray from ``center`` leaves the set, so it lies exactly on the boundary.
    """
    out = np.empty((n, 2))
    for k, a in enumerate(np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)):
        d = np.zeros(center.shape[0])
        d[i], d[j] = np.cos(a), np.sin(a)
        s = convex.ray_limit(center, d)
        out[k] = (center[i] + s * d[i], center[j] + s * d[j])
    return out


def plot_model(model: TorqueLimitModel, path: str | Path, joint_names: list[str]) -> Path:
    """Write a PNG: the support polygon with the centre of gravity, and torque-model slices."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    n = model.n_arm
    pairs = [(k, k + 1) for k in range(0, min(n - 1, 5), 2)] or [(0, 0)]
    fig, axes = plt.subplots(1, 1 + len(pairs), figsize=(4.2 * (1 + len(pairs)), 4.2))
    ax = axes[0]
    base = model.base_set
    poly = np.vstack([base.support_polygon, base.support_polygon[:1]])
    ax.fill(poly[:, 0], poly[:, 1], alpha=0.2, label="support polygon")
    ax.plot(base.foot_points[:, 0], base.foot_points[:, 1], "ko", label="feet")
    ax.plot(*base.com[:2], "r*", ms=14, label="centre of gravity")
    ax.plot(*model.state.ee_point[:2], "b^", ms=9, label="end effector")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("base (top view)")
    ax.legend(fontsize=7, loc="best")
    g = model.gravity_torques
    for ax, (i, j) in zip(axes[1:], pairs, strict=True):
        for convex, style, label in (
            (model.polytope, "-", "polytope (exact)"),
            (model.ellipsoid, "--", "ellipsoid (inner)"),
        ):
            o = slice_outline(convex, g, i, j)
            o = np.vstack([o, o[:1]])
            ax.plot(o[:, 0], o[:, 1], style, label=label)
        lim = model.torque_limits
        ax.add_patch(
            plt.Rectangle(
                (-lim[i], -lim[j]),
                2 * lim[i],
                2 * lim[j],
                fill=False,
                ls=":",
                color="gray",
                label="actuator limits",
            )
        )
        ax.plot(g[i], g[j], "k+", ms=12, label="g(q)")
        ax.set_xlabel(f"{joint_names[i]} [N m]")
        ax.set_ylabel(f"{joint_names[j]} [N m]")
        ax.set_title("torque model slice through g(q)")
        ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
