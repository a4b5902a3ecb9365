"""Draw the figures of the geometry page (docs/geometry.md) into docs/img/geometry_*.png.

Each figure is computed by the package's own functions (``pw.contacts``,
``pw.cobstacle``, ``pw.closest_points``, ``polyworld.view.plot``) on the seed's worked
examples, so the pictures show what the code computes.

Run: ``.venv/bin/python docs/make_geometry_figures.py`` (needs the ``plots`` extra).
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import polyworld as pw  # noqa: E402
from polyworld.view.plot import plot_cobstacle_slices  # noqa: E402

OUT = Path(__file__).resolve().parent / "img"
ROBOT = pw.Polygon([(0.0, -1.0), (1.0, -0.4), (-1.0, 1.0)])  # the seed's figure F.6
OBSTACLE = pw.Polygon([(0.0, 0.0), (3.0, 0.5), (2.5, 2.5), (0.5, 2.0)])
BLUE, ORANGE, GREEN, GREY = "#1f77b4", "#ff7f0e", "#2ca02c", "#7f7f7f"


def _fill(ax, P, color, alpha=0.35, label=None, **kw):
    v = np.asarray(P.vertices if hasattr(P, "vertices") else P)
    ax.fill(v[:, 0], v[:, 1], color=color, alpha=alpha, label=label, lw=0)
    ax.plot(*np.vstack([v, v[:1]]).T, color=color, lw=kw.get("lw", 1.5))


def _line(ax, a, b, c, lim, **kw):
    """The line a x + b y = c across the square [-lim, lim]^2."""
    t = np.linspace(-lim, lim, 2)
    if abs(b) > abs(a):
        ax.plot(t, (c - a * t) / b, **kw)
    else:
        ax.plot((c - b * t) / a, t, **kw)


def _square(ax, lo, hi):
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.grid(alpha=0.25)


def _save(fig, path: Path, title: str | None = None) -> None:
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def halfplanes(path: Path) -> None:
    """F.1: the seed's convex region h1- n h2- n h3- with h1 = -x + y - 3, h2 = -y, h3 = x."""
    H = np.array([[-1.0, 1.0, 3.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])  # rows (a, b, c): a x + b y - c <= 0
    P = pw.Polygon.from_halfplanes(H)
    fig, ax = plt.subplots(figsize=(4.6, 4.2))
    _fill(ax, P, BLUE, label="$h_1^- \\cap h_2^- \\cap h_3^-$")
    for k, (a, b, c) in enumerate(H, 1):
        _line(ax, a, b, c, 5, color=GREY, lw=1, ls="--")
        # the outward normal (a, b), drawn from the middle of the polygon's edge on this line
        on = [v for v in P.vertices if abs(a * v[0] + b * v[1] - c) < 1e-9]
        m = np.mean(on, axis=0)
        n = np.array([a, b]) / math.hypot(a, b)
        ax.annotate("", m + 0.9 * n, m, arrowprops=dict(arrowstyle="->", color=ORANGE, lw=1.5))
        ax.text(*(m + 1.1 * n), f"$n_{k}$", color=ORANGE, ha="center", va="center")
    ax.set_title("F.1: a convex polygon is an intersection of half-planes", fontsize=9)
    ax.legend(loc="lower left", fontsize=8)
    _square(ax, (-4.5, -1.5), (1.5, 4.5))
    _save(fig, path)


def contact_panels(path: Path) -> None:
    """F.2: the seed's figure F.7, the robot overlapping (a) and clear of (b) the obstacle, with the half-spaces."""
    poses = {"(a) in collision": (1.6, 1.2, 0.0), "(b) clear": (3.6, -0.6, 0.0)}
    C = pw.contacts(ROBOT, OBSTACLE, 0.0)
    CO = pw.cobstacle(ROBOT, OBSTACLE, 0.0)
    fig, axes = plt.subplots(1, 2, figsize=(8.4, 4.2))
    for ax, (title, q) in zip(axes, poses.items()):
        _fill(ax, OBSTACLE, GREY, label="obstacle $\\mathcal{W}$")
        _fill(ax, CO, BLUE, alpha=0.12, label="C-obstacle at $\\theta = 0$")
        _fill(ax, ROBOT.transformed(q), ORANGE, label="robot $R(q)$")
        ax.plot(q[0], q[1], "o", color="black", ms=4)
        failed = []
        for c in C:
            a, b, cc = c.halfspace
            inside = a * q[0] + b * q[1] - cc <= 0
            _line(ax, a, b, cc, 8, color=GREEN if inside else "red", lw=0.8, alpha=0.8)
            if not inside:
                i, j = c.robot_index + 1, c.obstacle_index + 1
                failed.append(f"$E^R_{i}, o_{j}$" if c.kind == "A" else f"$E^W_{j}, r_{i}$")
        verdict = "every half-space holds" if not failed else "fails: " + ", ".join(failed)
        ax.set_title(f"{title}: {verdict}", fontsize=9)
        _square(ax, (-2.0, -2.5), (5.0, 4.0))
    axes[0].legend(loc="lower right", fontsize=7)
    _save(fig, path, "F.2: the 7 contact half-spaces (green: the reference point satisfies it; red: it does not)")


def star(path: Path) -> None:
    """F.3: the merged normals of the obstacle and the negated robot, and the C-obstacle O - R they give."""
    theta = 0.4
    Rt = ROBOT.transformed((0.0, 0.0, theta))
    CO = pw.cobstacle(ROBOT, OBSTACLE, theta)
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(8.4, 4.2))
    ax0.add_patch(plt.Circle((0, 0), 1.0, fill=False, color=GREY, lw=0.8))
    for k, n in enumerate(OBSTACLE.normals, 1):
        ax0.annotate("", n, (0, 0), arrowprops=dict(arrowstyle="->", color=GREY, lw=1.8))
        ax0.text(*(1.18 * n), f"$n^W_{k}$", ha="center", va="center", fontsize=8)
    for k, n in enumerate(Rt.normals, 1):
        ax0.annotate("", -n, (0, 0), arrowprops=dict(arrowstyle="->", color=ORANGE, lw=1.8))
        ax0.text(*(-1.18 * n), f"$-n^R_{k}$", ha="center", va="center", fontsize=8, color=ORANGE)
    ax0.set_title("obstacle normals and negated robot normals,\nsorted by angle: each edge of CO in turn", fontsize=9)
    _square(ax0, (-1.5, -1.5), (1.5, 1.5))
    _fill(ax1, OBSTACLE, GREY, label="obstacle $\\mathcal{W}$")
    _fill(ax1, CO, BLUE, alpha=0.2, label="$\\mathcal{W} \\ominus R(\\theta)$")
    for v in CO.vertices:  # the robot touching the obstacle, its reference point on each C-obstacle vertex
        ax1.plot(*np.vstack([Rt.vertices + v, Rt.vertices[:1] + v]).T, color=ORANGE, lw=0.6, alpha=0.7)
        ax1.plot(*v, "o", color=BLUE, ms=3)
    ax1.set_title(f"the C-obstacle at $\\theta$ = {theta}: {len(CO.vertices)} vertices = {len(OBSTACLE.vertices)} + "
                  f"{len(ROBOT.vertices)},\nthe robot drawn touching W at each", fontsize=9)
    ax1.legend(loc="lower right", fontsize=7)
    _square(ax1, (-2.0, -2.0), (5.0, 4.5))
    _save(fig, path, "F.3: the star algorithm merges the two normal sequences in O(n + m)")


def slices(path: Path) -> None:
    """F.4: the C-obstacle of a triangle robot and a five-sided obstacle, stacked along theta (the seed's F.8)."""
    robot = pw.Polygon([(-0.4, -0.3), (0.6, 0.0), (-0.4, 0.3)])
    obstacle = pw.Polygon([(0.0, 0.0), (1.5, -0.3), (2.2, 0.8), (1.2, 1.8), (0.1, 1.2)])
    plot_cobstacle_slices(robot, obstacle, np.linspace(-math.pi, math.pi, 25), path=path)


def gjk(path: Path) -> None:
    """F.5: distance of two convex polygons = distance of their Minkowski difference Z = A - B from the origin."""
    A = pw.Polygon([(0.0, 0.0), (2.0, -0.5), (2.5, 1.0), (0.8, 1.8)])
    B = pw.Polygon([(3.6, 1.6), (5.0, 1.2), (5.2, 2.8), (4.0, 3.0)])
    r = pw.closest_points(A, B)
    Z = np.array([a - b for a in A.vertices for b in B.vertices])
    Zp = pw.Polygon(Z[_hull(Z)])
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(8.4, 4.0))
    _fill(ax0, A, BLUE, label="A")
    _fill(ax0, B, ORANGE, label="B")
    ax0.plot(*np.array([r.point_a, r.point_b]).T, "k-o", ms=3, lw=1)
    ax0.set_title(f"d(A, B) = {r.distance:.3f}: witness points $a^*$, $b^*$", fontsize=9)
    ax0.legend(loc="upper left", fontsize=8)
    _square(ax0, (-0.5, -1.0), (5.7, 3.5))
    _fill(ax1, Zp, GREEN, label="$Z = A \\ominus B$")
    ax1.plot(0, 0, "k+", ms=10)
    z = r.point_a - r.point_b
    ax1.plot(*np.array([(0, 0), z]).T, "k-o", ms=3, lw=1)
    ax1.text(*(z + (-1.9, -0.05)), "$z^* = a^* - b^*$", fontsize=8)
    ax1.text(-0.35, 0.2, "origin", fontsize=8)
    ax1.set_title(f"the same distance, from the origin to Z: |z*| = {np.hypot(*z):.3f}", fontsize=9)
    ax1.legend(loc="lower left", fontsize=8)
    _square(ax1, (-5.7, -3.8), (0.8, 1.0))
    _save(fig, path, "F.5: GJK needs only Z's support points $s_Z(x) = s_A(x) - s_B(-x)$ (F.14), never Z itself")


def _cross(u, v) -> float:
    return u[0] * v[1] - u[1] * v[0]


def _hull(P: np.ndarray) -> list[int]:
    """Indices of the convex hull of points P, counter-clockwise (Andrew's monotone chain), for the drawing only."""
    idx = sorted(range(len(P)), key=lambda i: (P[i, 0], P[i, 1]))

    def chain(order):
        out = []
        for i in order:
            while len(out) >= 2 and _cross(P[out[-1]] - P[out[-2]], P[i] - P[out[-2]]) <= 0:
                out.pop()
            out.append(i)
        return out[:-1]

    return chain(idx) + chain(idx[::-1])


def main() -> None:
    OUT.mkdir(exist_ok=True)
    for name, draw in [("halfplanes", halfplanes), ("contacts", contact_panels), ("star", star), ("slices", slices),
                       ("gjk", gjk)]:  # fmt: skip
        p = OUT / f"geometry_{name}.png"
        draw(p)
        print(p)


if __name__ == "__main__":
    main()
