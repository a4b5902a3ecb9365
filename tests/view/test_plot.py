"""Tests of the pictures (seed figure F.8) and of the optional-dependency error."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from polyworld import GeometryError, Polygon

pytest.importorskip("matplotlib")

from polyworld.view.plot import PlotsNotInstalled, plot_cobstacle_slices, plot_polygons  # noqa: E402

ROBOT = Polygon([(-0.4, -0.5), (0.8, 0.0), (-0.4, 0.5)])  # a triangle, as in figure F.8
PENTAGON = Polygon([(2.0, 1.0), (3.5, 0.8), (4.2, 2.0), (3.3, 3.1), (2.1, 2.6)])


def read_png(path):
    import matplotlib.image as mpimg

    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    return mpimg.imread(path)


def assert_nontrivial(img):
    h, w = img.shape[:2]
    assert h >= 300 and w >= 300
    rgb = img[..., :3].reshape(-1, 3)
    colours = np.unique(np.round(rgb * 255).astype(np.uint8), axis=0)
    assert len(colours) > 100  # filled translucent slices in many shades, not a blank canvas
    assert (rgb.min(axis=1) < 0.9).mean() > 0.1  # a good share of the pixels is drawn on


def test_f8_picture(tmp_path):
    path = tmp_path / "f8.png"
    fig = plot_cobstacle_slices(ROBOT, PENTAGON, path=path)
    img = read_png(path)
    assert_nontrivial(img)
    ax3 = fig.axes[0]
    assert ax3.name == "3d"
    assert (ax3.get_xlabel(), ax3.get_ylabel()) == ("x", "y") and "θ" in ax3.get_zlabel()
    assert len(ax3.collections[0].get_paths()) == 25  # one filled polygon per default slice
    assert len(fig.axes) == 2  # the side panel of the robot and the obstacle


def test_slices_into_given_axes_and_nonconvex(tmp_path):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure()
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="3d")
    L = Polygon([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    out = plot_cobstacle_slices(ROBOT, L, thetas=[0.0, 0.5, 1.0], ax=ax)
    assert out is fig and len(fig.axes) == 1
    fig.savefig(tmp_path / "l.png")  # Poly3DCollection projects its paths when drawn
    assert len(ax.collections[0].get_paths()) == 3 * len(L.convex_parts())
    assert_nontrivial(read_png(tmp_path / "l.png"))


def test_plot_polygons(tmp_path):
    fig = plot_polygons([ROBOT, PENTAGON.vertices], path=tmp_path / "p.png", labels=["R", "O"], title="t")
    assert len(fig.axes[0].patches) == 2
    assert read_png(tmp_path / "p.png").shape[0] > 100


def test_bad_input():
    with pytest.raises(GeometryError, match="thetas"):
        plot_cobstacle_slices(ROBOT, PENTAGON, thetas=[0.0, float("nan")])
    with pytest.raises(GeometryError, match="at least one heading"):
        plot_cobstacle_slices(ROBOT, PENTAGON, thetas=[])
    with pytest.raises(GeometryError, match="obstacle"):
        plot_cobstacle_slices(ROBOT, [(0, 0), (1, 1)])


def test_missing_matplotlib_says_how_to_install(monkeypatch):
    for name in list(sys.modules):
        if name == "matplotlib" or name.startswith(("matplotlib.", "mpl_toolkits")):
            monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # `import matplotlib` now raises ImportError
    with pytest.raises(ImportError, match=r'pip install "polyworld\[plots\]"') as info:
        plot_cobstacle_slices(ROBOT, PENTAGON)
    assert isinstance(info.value, PlotsNotInstalled)
    from gymnasium.error import DependencyNotInstalled

    assert isinstance(info.value, DependencyNotInstalled)
    with pytest.raises(PlotsNotInstalled):
        plot_polygons([ROBOT])
