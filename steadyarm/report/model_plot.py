"""Plot of a torque-limit model: support polygon and 2-D slices of the torque set (FIG. 2C)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from steadyarm.report.figures import closed, plt, save_figure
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


def joint_pairs(n_arm: int) -> list[tuple[int, int]]:
    """The joint pairs of the slices: every arm joint in at least one, in order.

    ``(0, 1), (2, 3), ...``; an odd count ends with ``(n - 2, n - 1)`` (a 7-joint arm's last
    joint shares a slice with the sixth); a single joint gets ``(0, 0)``, drawn as an interval.
    """
    if n_arm < 2:
        return [(0, 0)]
    pairs = [(k, k + 1) for k in range(0, n_arm - 1, 2)]
    if n_arm % 2:
        pairs.append((n_arm - 2, n_arm - 1))
    return pairs


def plot_model(
    model: TorqueLimitModel,
    path: str | Path,
    joint_names: list[str],
    *,
    robot: str,
    pose: str,
) -> Path:
    """Write a PNG: the support polygon with the centre of gravity, and torque-model slices.

    Every arm joint is on an axis of at least one slice (:func:`joint_pairs`); the figure's
    title names the robot and the pose.

    Args:
        model: The model to draw.
        path: The PNG file (folders created).
        joint_names: The arm joints' names, for the slices' axes.
        robot: The robot's name, for the title.
        pose: The pose's name (or a description of the configuration), for the title.

    Returns:
        ``path``.
    """
    pairs = joint_pairs(model.n_arm)
    panels = 1 + len(pairs)
    cols = panels if panels <= 4 else 3
    rows = -(-panels // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 4.2 * rows + 0.4), squeeze=False)
    flat = list(axes.flat)
    _draw_base(flat[0], model)
    for ax, (i, j) in zip(flat[1:panels], pairs, strict=True):
        _draw_slice(ax, model, i, j, joint_names)
    for ax in flat[panels:]:
        ax.axis("off")
    fig.suptitle(
        f"{robot}, pose {pose}: base and arm-torque model "
        f"({model.n_arm} arm joint{'s' if model.n_arm != 1 else ''})"
    )
    return save_figure(fig, path, dpi=110)


def _draw_base(ax: Any, model: TorqueLimitModel) -> None:
    """Top view of the base: support polygon, feet, centre of gravity, end effector [m]."""
    base = model.base_set
    poly = closed(base.support_polygon)
    ax.fill(poly[:, 0], poly[:, 1], alpha=0.2, label="support polygon")
    ax.plot(base.foot_points[:, 0], base.foot_points[:, 1], "ko", label="feet")
    ax.plot(*base.com[:2], "r*", ms=14, label="centre of gravity")
    ax.plot(*model.state.ee_point[:2], "b^", ms=9, label="end effector")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("base (top view)")
    ax.legend(fontsize=7, loc="best")


def _draw_slice(ax: Any, model: TorqueLimitModel, i: int, j: int, joint_names: list[str]) -> None:
    """The slice of the polytope and the ellipsoid through g(q) in joints i and j [N m]."""
    if i == j:
        _draw_interval(ax, model, i, joint_names)
        return
    g = model.gravity_torques
    for convex, style, label in (
        (model.polytope, "-", "polytope (exact)"),
        (model.ellipsoid, "--", "ellipsoid (inner)"),
    ):
        o = closed(slice_outline(convex, g, i, j))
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


def _draw_interval(ax: Any, model: TorqueLimitModel, i: int, joint_names: list[str]) -> None:
    """A one-joint arm: the allowable interval of its torque about g(q) [N m]."""
    g = model.gravity_torques
    e = np.zeros_like(g)
    e[i] = 1.0
    for row, (convex, label) in enumerate(
        ((model.polytope, "polytope (exact)"), (model.ellipsoid, "ellipsoid (inner)"))
    ):
        lo, hi = g[i] - convex.ray_limit(g, -e), g[i] + convex.ray_limit(g, e)
        ax.plot([lo, hi], [row, row], "-", lw=4, label=label)
    lim = model.torque_limits[i]
    ax.axvline(-lim, ls=":", color="gray", label="actuator limits")
    ax.axvline(lim, ls=":", color="gray")
    ax.plot(g[i], 0.5, "k+", ms=12, label="g(q)")
    ax.set_yticks([])
    ax.set_ylim(-1.0, 2.0)
    ax.set_xlabel(f"{joint_names[i]} [N m]")
    ax.set_title("torque model along the arm's one joint")
    ax.legend(fontsize=7, loc="best")
