"""Pictures of polygons and configuration-space obstacles (matplotlib, optional).

:func:`plot_cobstacle_slices` draws the seed's figure F.8: the C-obstacle of a robot
and an obstacle in ``Q = SE(2)`` as a stack of slices ``CO(theta)`` along a vertical
``theta`` axis (seed F.4), beside a panel showing the robot and the obstacle
themselves.  :func:`plot_polygons` is a quick 2D plot.

matplotlib is an optional dependency (``pip install "polyworld[plots]"``), imported
only when a function here is called.  Figures are made with the Agg canvas directly
(no pyplot, no global state, no window): save them with ``fig.savefig`` or the
``path`` argument.  The geometry comes from :mod:`polyworld.geometry.cspace`; nothing here
computes any.
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium.error import DependencyNotInstalled

from polyworld.errors import GeometryError
from polyworld.geometry.polygon import as_polygon

__all__ = ["PlotsNotInstalled", "plot_cobstacle_slices", "plot_polygons"]

_PIP_HINT = 'matplotlib is not installed; run `pip install "polyworld[plots]"` to draw pictures'


class PlotsNotInstalled(DependencyNotInstalled, ImportError):
    """matplotlib is missing: gymnasium's ``DependencyNotInstalled``, also an ImportError."""


def _mpl():
    """Import what the plots need, or raise :class:`PlotsNotInstalled` with the pip command."""
    try:
        import matplotlib as mpl
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    except ImportError as exc:
        raise PlotsNotInstalled(_PIP_HINT) from exc
    return mpl, Figure, FigureCanvasAgg, Poly3DCollection


def _new_figure(figsize):
    _, Figure, FigureCanvasAgg, _ = _mpl()
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _draw_polygon_2d(ax, P, **kw):
    from matplotlib.patches import Polygon as Patch

    ax.add_patch(Patch(np.asarray(P.vertices), closed=True, **kw))


def plot_polygons(polys, ax=None, path=None, labels=None, colors=None, title=None, alpha=0.5):
    """Draw polygons in the plane (world frame), filled and outlined.

    Parameters
    ----------
    polys : sequence of Polygon or (n, 2) arrays
        The polygons to draw.
    ax : matplotlib Axes, optional
        Draw into this 2D axes; a new figure is made when omitted.
    path : str or Path, optional
        Save the figure there (PNG, through Agg).
    labels, colors : sequence, optional
        One legend label / colour per polygon.
    title : str, optional
        Axes title.
    alpha : float
        Fill opacity.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ImportError
        :class:`PlotsNotInstalled` when matplotlib is missing.
    """
    mpl, *_ = _mpl()
    P = [as_polygon(p, f"polys[{k}]") for k, p in enumerate(polys)]
    fig = ax.figure if ax is not None else _new_figure((5, 5))
    if ax is None:
        ax = fig.add_subplot(1, 1, 1)
    cycle = mpl.rcParams["axes.prop_cycle"].by_key().get("color", ["C0"])
    for k, p in enumerate(P):
        col = colors[k] if colors is not None else cycle[k % len(cycle)]
        lab = labels[k] if labels is not None else None
        _draw_polygon_2d(ax, p, facecolor=col, edgecolor="k", alpha=alpha, lw=1.0, label=lab)
    if P:
        B = np.array([p.bounds for p in P])
        lo, hi = B[:, :2].min(axis=0), B[:, 2:].max(axis=0)
        pad = 0.05 * float(max(hi - lo)) + 1e-9
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    if title:
        ax.set_title(title)
    if labels is not None:
        ax.legend(loc="best", fontsize="small")
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def plot_cobstacle_slices(robot, obstacle, thetas=None, path=None, ax=None):
    """Draw the C-obstacle in SE(2) as slices ``CO(theta)`` stacked along theta (seed F.4, fig. F.8).

    Parameters
    ----------
    robot : Polygon or array_like
        The robot in its local frame (vertices about its reference point).
    obstacle : Polygon or array_like
        The obstacle, world frame.  Either may be non-convex: each slice is then
        drawn as its convex pieces (:func:`polyworld.geometry.cspace.cobstacle_parts`).
    thetas : array_like, optional
        Headings of the slices; default 25 headings evenly spaced over
        ``[-pi, pi]``.
    path : str or Path, optional
        Save the figure there as a PNG (Agg canvas).
    ax : mpl_toolkits.mplot3d Axes3D, optional
        Draw the slices into this 3D axes only; without it a new figure is made
        with the 3D stack on the left and a panel of the robot (at the origin,
        ``theta = 0``) and the obstacle on the right.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ImportError
        :class:`PlotsNotInstalled` when matplotlib is missing.
    GeometryError
        For invalid shapes or headings.

    Notes
    -----
    Each slice ``CO(theta)`` is a filled translucent polygon at height ``theta``,
    coloured by heading; the robot at ``(x, y, theta)`` collides exactly when that
    point lies inside the stack.
    """
    from polyworld.geometry.cspace import cobstacle_slices

    mpl, _, _, Poly3DCollection = _mpl()
    R = as_polygon(robot, "robot")
    O = as_polygon(obstacle, "obstacle")
    T = np.linspace(-math.pi, math.pi, 25) if thetas is None else thetas
    slices = cobstacle_slices(R, O, T)
    T = np.atleast_1d(np.asarray(T, dtype=np.float64))
    if T.size == 0:
        raise GeometryError("thetas (current value: []) must hold at least one heading")
    pieces = [s if isinstance(s, list) else [s] for s in slices]

    if ax is None:
        fig = _new_figure((10.5, 6.0))
        gs = fig.add_gridspec(1, 2, width_ratios=[2.2, 1.0])
        ax3 = fig.add_subplot(gs[0, 0], projection="3d")
        ax2 = fig.add_subplot(gs[0, 1])
    else:
        fig = ax.figure
        ax3, ax2 = ax, None

    cmap = mpl.colormaps["viridis"]
    tmin, tmax = float(T.min()), float(T.max())
    span = tmax - tmin if tmax > tmin else 1.0
    verts, faces, edges = [], [], []
    for t, parts in zip(T.tolist(), pieces):
        col = cmap(0.1 + 0.8 * (t - tmin) / span)
        for P in parts:
            V = P.vertices
            verts.append(np.column_stack([V, np.full(len(V), t)]))
            faces.append((*col[:3], 0.30))
            edges.append((*(0.6 * np.asarray(col[:3])), 0.9))
    ax3.add_collection3d(Poly3DCollection(verts, facecolors=faces, edgecolors=edges, linewidths=0.6))
    allv = np.concatenate([v[:, :2] for v in verts])
    lo, hi = allv.min(axis=0), allv.max(axis=0)
    pad = 0.05 * float(max(hi - lo))
    ax3.set_xlim(lo[0] - pad, hi[0] + pad)
    ax3.set_ylim(lo[1] - pad, hi[1] + pad)
    ax3.set_zlim(tmin, tmin + span)
    ax3.set_xlabel("x")
    ax3.set_ylabel("y")
    ax3.set_zlabel("θ (rad)")
    ax3.view_init(elev=18, azim=-58)
    ax3.set_title(f"C-obstacle CO(θ) = O ⊖ R(θ): {len(T)} slices")

    if ax2 is not None:
        _draw_polygon_2d(ax2, O, facecolor="0.55", edgecolor="k", lw=1.2, label="obstacle O")
        _draw_polygon_2d(ax2, R, facecolor="tab:orange", edgecolor="k", lw=1.2, alpha=0.85,
                         label="robot R at q = (0, 0, 0)")
        ax2.plot([0.0], [0.0], marker="+", color="k", ms=10, mew=1.5)
        B = np.array([R.bounds, O.bounds])
        lo2, hi2 = B[:, :2].min(axis=0), B[:, 2:].max(axis=0)
        pad2 = 0.08 * float(max(hi2 - lo2))
        ax2.set_xlim(lo2[0] - pad2, hi2[0] + pad2)
        ax2.set_ylim(lo2[1] - pad2, hi2[1] + pad2)
        ax2.set_aspect("equal")
        ax2.set_xlabel("x")
        ax2.set_ylabel("y")
        ax2.set_title("workspace")
        ax2.legend(loc="upper left", fontsize="small", framealpha=0.9)
        ax2.grid(True, lw=0.3)
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig
