"""The doors' geodesic of the maze and rooms levels: cell graphs, door tables and door_distance.

The reference is tests/naive.py's Dijkstra over the point, the doors and the goal, with
its own cell lookup; the hand-worked case is a 2 x 2 maze.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from naive import door_distance as naive_door_distance

from polyworld.sim.families import MAX_DOORS, CellGraph, door_distance, door_table, family

LEVELS = 300


def _cell_box(cells, c):
    i, j = divmod(c, cells.n)
    h = cells.pitch
    return cells.x0 + i * h, cells.y0 + j * h, cells.x0 + (i + 1) * h, cells.y0 + (j + 1) * h


def test_two_by_two_maze_by_hand():
    # cells (0,0)=0, (0,1)=1, (1,0)=2, (1,1)=3 of side 1; the walls open 0-2, 2-3 and 3-1, so 0 and 1 meet only round
    doors = np.array([[1.0, 0.5], [1.5, 1.0], [1.0, 1.5]])
    cells = CellGraph(0.0, 0.0, 1.0, 2, doors, np.array([[0, 2], [2, 3], [3, 1]]))
    t = door_table(cells)
    assert door_distance(t, 0.5, 0.5, 0.5, 1.5) == pytest.approx(1.0 + math.sqrt(2.0), rel=1e-15)
    assert door_distance(t, 0.5, 0.5, 0.25, 0.75) == math.hypot(0.25, 0.25)  # one cell: the straight line
    assert door_distance(t, 0.5, 0.5, 1.5, 0.5) == pytest.approx(1.0, rel=1e-15)  # through door 0, in line
    assert door_distance(t, 0.2, 0.2, 0.2, 0.2) == 0.0


@pytest.mark.parametrize("name", ["mazes", "rooms"])
def test_door_distance_equals_dijkstra(name):
    fam = family(name)
    rng = np.random.default_rng(5)
    for k in rng.integers(0, 10**9, LEVELS).tolist():
        cells = fam.level("box", k).cells
        t = door_table(cells)
        size = cells.n * cells.pitch
        for p, g in rng.uniform(0.0, size, (4, 2, 2)):
            d = door_distance(t, p[0], p[1], g[0], g[1])
            assert d == pytest.approx(naive_door_distance(cells, p, g), rel=1e-12, abs=1e-12), (k, p, g)
            assert d >= math.dist(p, g) - 1e-12


@pytest.mark.parametrize("name", ["mazes", "rooms"])
def test_cell_graphs_are_sound(name):
    """Every door lies on the wall between the two cells it joins, in a gap of that wall (no obstacle holds it), the
    graph joins every cell, and a level has at most max_doors() doors."""
    fam = family(name)
    for k in range(2000):
        lvl = fam.level("box", k)
        cells = lvl.cells
        n, P = cells.n, cells.doors.shape[0]
        assert n * n - 1 <= P <= fam.max_doors()
        parent = list(range(n * n))

        def root(c, parent=parent):
            while parent[c] != c:
                c = parent[c]
            return c

        for (x, y), (a, b) in zip(cells.doors, cells.joins):
            A, B = _cell_box(cells, a), _cell_box(cells, b)
            ia, ja = divmod(int(a), n)
            ib, jb = divmod(int(b), n)
            assert abs(ia - ib) + abs(ja - jb) == 1  # neighbours
            if ia != ib:
                assert x == max(A[0], B[0]) and max(A[1], B[1]) < y < min(A[3], B[3])
            else:
                assert y == max(A[1], B[1]) and max(A[0], B[0]) < x < min(A[2], B[2])
            for P_ in lvl.world.obstacles:  # bars: the door's midpoint is outside every box
                x0, y0, x1, y1 = P_.bounds
                assert not (x0 <= x <= x1 and y0 <= y <= y1), (k, x, y)
            parent[root(int(a))] = root(int(b))
        assert len({root(c) for c in range(n * n)}) == 1
        assert np.isfinite(door_table(cells)).all()


@pytest.mark.parametrize("name", ["mazes", "rooms"])
def test_continuous_across_each_door(name):
    """Just either side of a door's midpoint the two cells' values differ by at most the step across."""
    fam = family(name)
    eps = 1e-6
    for k in range(50):
        cells = fam.level("box", k).cells
        t = door_table(cells)
        g = (0.37 * cells.n * cells.pitch, 0.81 * cells.n * cells.pitch)
        for (x, y), (a, b) in zip(cells.doors, cells.joins):
            dx, dy = (eps, 0.0) if divmod(int(a), cells.n)[0] != divmod(int(b), cells.n)[0] else (0.0, eps)
            lo = door_distance(t, x - dx, y - dy, *g)
            hi = door_distance(t, x + dx, y + dy, *g)
            assert abs(lo - hi) <= 2.0 * eps + 1e-9, (k, x, y)


def test_too_many_doors_refused():
    cells = family("mazes", cells=17).level("box", 0).cells
    assert cells.doors.shape[0] == 17 * 17 - 1 > MAX_DOORS
    with pytest.raises(ValueError, match="MAX_DOORS"):
        door_table(cells)
    assert family("mazes", cells=16).max_doors() == 255 <= MAX_DOORS


def test_clutter_has_no_cells():
    fam = family("clutter")
    assert fam.level("box", 0).cells is None and fam.max_doors() is None


def test_rooms_without_loops_are_trees():
    fam = family("rooms", rooms=4, loops=0.0)
    assert fam.max_doors() == 15
    assert all(fam.level("box", k).cells.doors.shape[0] == 15 for k in range(50))
