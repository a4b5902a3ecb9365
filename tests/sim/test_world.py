"""World: construction, validation, robots, layouts, the generator, files and resolve_world."""

from __future__ import annotations

import json
import math
import pickle

import naive
import numpy as np
import pytest

import polyworld as pw
from polyworld.errors import GeometryError, PolyworldError
from polyworld.geometry.polygon import Polygon
from polyworld.sim.world import (
    LAYOUTS,
    ROBOT_PRESETS,
    WALL_THICKNESS,
    InfeasibleError,
    PackedWorld,
    World,
    _extent,
    resolve_world,
    robot_preset,
)

SQUARE = [(2, 2), (3, 2), (3, 3), (2, 3)]
ELL = [(5, 5), (7, 5), (7, 6), (6, 6), (6, 8), (5, 8)]  # non-convex, 2 convex parts


# ============================================================================ construction
def test_world_fields_and_walls():
    w = World([SQUARE, ELL], bounds=(0, 0, 10, 8), robot="box", name="two")
    assert w.bounds == (0.0, 0.0, 10.0, 8.0) and w.name == "two" and w.size == (10.0, 8.0)
    assert len(w.obstacles) == 2 and all(isinstance(P, Polygon) for P in w.obstacles)
    assert w.obstacles[1].is_convex is False
    assert len(w.walls) == 4 and w.all_obstacles == w.obstacles + w.walls
    # Walls lie just outside the bounds: they touch the boundary, never enter it.
    for W in w.walls:
        x0, y0, x1, y1 = W.bounds
        assert max(x1 - x0, y1 - y0) >= WALL_THICKNESS
        ix = min(x1, 10) - max(x0, 0)
        iy = min(y1, 8) - max(y0, 0)
        assert ix <= 0 or iy <= 0  # no interior overlap with the bounds box
    # Every boundary point of the bounds touches a wall: sample them.
    for t in np.linspace(0, 1, 21):
        for p in [(10 * t, 0), (10 * t, 8), (0, 8 * t), (10, 8 * t)]:
            assert any(W.contains(p) for W in w.walls)


def test_packed_layout_matches_convex_parts():
    w = World([SQUARE, ELL], bounds=(0, 0, 10, 10))
    pk = w.packed
    assert isinstance(pk, PackedWorld) and pk is w.packed  # cached
    assert pk.vertices.dtype == np.float64 and pk.offsets.dtype == np.int64 and pk.owner.dtype == np.int64
    parts = [(i, part) for i, P in enumerate(w.all_obstacles) for part in P.convex_parts()]
    assert pk.offsets.shape == (len(parts) + 1,) and pk.owner.shape == (len(parts),)
    assert pk.offsets[0] == 0 and pk.offsets[-1] == pk.vertices.shape[0]
    assert len(parts) == 1 + 2 + 4  # square, L in two parts, four walls
    for k, (i, part) in enumerate(parts):
        assert pk.owner[k] == i
        np.testing.assert_array_equal(pk.vertices[pk.offsets[k]:pk.offsets[k + 1]], part.vertices)
    # The parts cover the L exactly: areas add up.
    a = sum(naive.polygon_area(pk.vertices[pk.offsets[k]:pk.offsets[k + 1]]) for k in range(len(parts)) if pk.owner[k] == 1)
    assert a == pytest.approx(Polygon(ELL).area)
    with pytest.raises(ValueError):
        pk.vertices[0, 0] = 1.0  # read-only


def test_robot_packed_is_local_frame():
    w = World(robot="lshape")
    rp = w.robot_packed
    assert rp.offsets.shape[0] - 1 == len(w.robot.convex_parts()) == 2
    assert sum(naive.polygon_area(rp.vertices[rp.offsets[k]:rp.offsets[k + 1]]) for k in range(2)) == pytest.approx(w.robot.area)


def test_world_is_immutable_and_hashable():
    w = World([SQUARE])
    with pytest.raises(AttributeError, match="immutable"):
        w.bounds = (0, 0, 1, 1)
    w2 = World([Polygon(SQUARE)])
    assert w == w2 and hash(w) == hash(w2) and len({w, w2}) == 1
    assert w != w.with_robot("rod") and w.with_robot("rod").robot == robot_preset("rod")
    assert w.with_robot("rod").obstacles == w.obstacles
    assert w != World([SQUARE], name="other")
    assert pickle.loads(pickle.dumps(w.with_robot("lshape"))) == w.with_robot("lshape")


def test_clockwise_obstacle_is_accepted_and_reoriented():
    w = World([SQUARE[::-1]])
    assert naive.polygon_area(w.obstacles[0].vertices) > 0


# ============================================================================ validation
@pytest.mark.parametrize(
    "bad, index",
    [([SQUARE, [(0, 0), (1, 1)]], 1), (["square"], 0), ([SQUARE, SQUARE, None], 2), ([[(0, 0), (1, 0), (2, 0)]], 0),
     ([SQUARE, [(0, 0), (2, 2), (2, 0), (0, 2)]], 1), ([[(0, 0), (1, 0), (float("nan"), 1)]], 0)],
)
def test_obstacle_that_is_not_a_polygon_names_its_index(bad, index):
    with pytest.raises(GeometryError, match=rf"obstacles\[{index}\]"):
        World(bad)


def test_obstacles_must_be_a_sequence():
    with pytest.raises(GeometryError, match="sequence of polygons"):
        World(Polygon(SQUARE))
    with pytest.raises(GeometryError, match="sequence of polygons"):
        World(3)


def test_obstacle_outside_bounds_is_rejected():
    with pytest.raises(GeometryError, match=r"obstacles\[1\].*entirely outside"):
        World([SQUARE, [(20, 20), (21, 20), (21, 21)]])
    # touching the bounds from outside counts as reaching them (closed sets)
    World([[(10, 0), (11, 0), (11, 1), (10, 1)]])


@pytest.mark.parametrize(
    "bounds", [(0, 0, 0, 10), (5, 0, 1, 10), (0, 3, 10, 3), (0, 0, 10), (0, 0, 10, float("inf")), "abcd", None, (0, 0, 10, float("nan"))]
)
def test_bad_bounds_raise(bounds):
    with pytest.raises(ValueError, match="bounds"):
        World(bounds=bounds)


def test_unknown_robot_names_value_and_choices():
    with pytest.raises(ValueError, match=r"'piano'.*\['box', 'triangle', 'lshape', 'rod'\]"):
        World(robot="piano")
    with pytest.raises(GeometryError, match="robot"):
        World(robot=[(0, 0), (1, 1)])


def test_name_must_be_a_string():
    with pytest.raises(ValueError, match="name"):
        World(name=3)


# ============================================================================ robots
@pytest.mark.parametrize("name", ROBOT_PRESETS)
def test_presets_are_centred_polygons(name):
    R = robot_preset(name)
    assert isinstance(R, Polygon) and R.area > 0
    np.testing.assert_allclose(R.centroid, 0.0, atol=1e-12)  # reference point at the centroid
    assert 0.25 <= R.radius <= 0.55  # ~0.3-0.8 units across, rod ~1.0
    assert World(robot=name).robot == R


def test_preset_shapes():
    assert robot_preset("lshape").is_convex is False
    assert _extent(robot_preset("rod")) == pytest.approx((math.hypot(1.0, 0.12), 0.12))
    assert _extent(robot_preset("box")) == pytest.approx((math.hypot(0.5, 0.3), 0.3))
    with pytest.raises(ValueError, match="presets"):
        robot_preset("piano")


def test_robot_polygon_and_vertex_list():
    tri = [(0.3, 0), (-0.2, 0.2), (-0.2, -0.2)]
    assert World(robot=tri).robot == Polygon(tri)
    assert World(robot=Polygon(tri)).robot == Polygon(tri)


# ============================================================================ layouts
@pytest.mark.parametrize("name", LAYOUTS)
def test_every_layout_builds(name):
    w = World.layout(name)
    assert w.name == name and w.bounds == (0.0, 0.0, 10.0, 10.0)
    assert w == World.layout(name)  # deterministic
    assert w.robot == robot_preset("rod" if name == "piano" else "box")
    if name != "empty":
        assert len(w.obstacles) >= 2
    # Obstacles stay (mostly) inside the bounds.
    for P in w.obstacles:
        x0, y0, x1, y1 = P.bounds
        assert x0 >= -1e-12 and y0 >= -1e-12 and x1 <= 10 + 1e-12 and y1 <= 10 + 1e-12


def test_cluttered_has_convex_and_nonconvex_obstacles_and_seeds():
    w = World.layout("cluttered")
    assert len(w.obstacles) == 12
    kinds = {P.is_convex for P in w.obstacles}
    assert kinds == {True, False}
    assert World.layout("cluttered", seed=3) != w and World.layout("cluttered", seed=3) == World.layout("cluttered", seed=3)
    assert World.layout("cluttered", seed=0) == w


def test_maze_seeds_give_different_mazes():
    assert World.layout("maze", seed=1) != World.layout("maze", seed=2)
    # A perfect 5 x 5 maze (a spanning tree of the 25 cells) keeps 2 n (n - 1) - (n^2 - 1) = 16
    # of the 40 inner wall segments: count the segment midpoints covered by a bar.
    for seed in (0, 5):
        w = World.layout("maze", seed=seed)
        mids = [(2.0 * (i + 1), 2.0 * j + 1.0) for i in range(4) for j in range(5)]
        mids += [(2.0 * i + 1.0, 2.0 * (j + 1)) for i in range(5) for j in range(4)]
        covered = sum(any(naive.point_in_polygon(m, P.vertices) for P in w.obstacles) for m in mids)
        assert covered == 16


def test_piano_gap_is_narrower_than_the_robot_but_wider_than_its_width():
    w = World.layout("piano")
    length, width = _extent(w.robot)
    lower, upper = sorted(w.obstacles, key=lambda P: P.bounds[1])
    gap = upper.bounds[1] - lower.bounds[3]
    assert gap == pytest.approx(w.piano_gap())
    assert width < gap < 1.0 <= length  # the rod is 1.0 long
    # The rod turned along the wall (vertical) in the gap meets the wall; across it, it does not.
    rod = w.robot.vertices
    walls = [P.vertices for P in w.obstacles]
    for y in np.linspace(5 - gap / 2, 5 + gap / 2, 7):
        assert any(naive.polygons_intersect(naive.transform(rod, (5.0, y, math.pi / 2)), O) for O in walls)
    assert not any(naive.polygons_intersect(naive.transform(rod, (5.0, 5.0, 0.0)), O) for O in walls)
    # The gap follows another robot.
    wt = World.layout("piano", robot="triangle")
    lt, wdt = _extent(wt.robot)
    assert wdt < wt.piano_gap() < lt


def test_unknown_layout_and_bad_seed():
    with pytest.raises(ValueError, match=r"'mazes'.*\['empty', 'cluttered', 'corridor', 'maze', 'piano'\]"):
        World.layout("mazes")
    with pytest.raises(ValueError, match="seed"):
        World.layout("maze", seed=1.5)


# ============================================================================ generator
def test_generate_is_reproducible_and_counts():
    w = World.generate(n_obstacles=7, seed=11)
    assert len(w.obstacles) == 7 and w == World.generate(n_obstacles=7, seed=11)
    assert w != World.generate(n_obstacles=7, seed=12)
    assert all(P.is_convex for P in World.generate(n_obstacles=10, seed=2, convex_only=True).obstacles)
    assert len(World.generate(n_obstacles=0).obstacles) == 0


def test_generate_keeps_passages_open():
    gap = 1.0
    w = World.generate(n_obstacles=12, size=(0.5, 1.5), seed=4, min_gap=gap)
    obs = [P.vertices for P in w.obstacles]
    for a in range(len(obs)):
        for b in range(a + 1, len(obs)):
            assert naive.polygon_distance(obs[a], obs[b]) >= gap - 1e-9
        x0, y0, x1, y1 = w.obstacles[a].bounds
        assert min(x0, y0, 10 - x1, 10 - y1) >= gap - 1e-9


def test_generate_sizes_and_bounds():
    w = World.generate(n_obstacles=6, size=(0.5, 0.5), seed=1, bounds=(100, -5, 110, 5))
    assert w.bounds == (100.0, -5.0, 110.0, 5.0)
    for P in w.obstacles:
        V = P.vertices
        D = max(np.hypot(*(V[i] - V[j])) for i in range(len(V)) for j in range(len(V)))
        assert D <= 0.5 + 1e-9


def _generate_in_python_floats(n, size, seed, min_gap, max_tries=200, bounds=(0.0, 0.0, 10.0, 10.0)):
    """World.generate's obstacle vertices, recomputed from the same draws in Python floats (math.cos, *, -, +).

    Python float arithmetic and math's functions do not depend on the CPU's vector units, so these are the
    vertices every machine must give.  None where generate finds no layout."""
    from polyworld.sim.world import _GENERATE_RESTARTS, _hull, _place_circles, _shape

    lo, hi = size
    rng = np.random.default_rng(seed)
    for _ in range(_GENERATE_RESTARTS):
        centres = _place_circles(rng, n, lo, hi, min_gap, bounds, max_tries)
        if len(centres) == n:
            break
    else:
        return None
    out = []
    for cx, cy, r in centres:
        if rng.uniform() < 1 / 3:
            V = _shape(("L", "T", "V")[int(rng.integers(0, 3))], r).tolist()
        else:
            k = int(rng.integers(5, 9))
            jit = rng.uniform(-0.3, 0.3, k).tolist()
            rad = [r * u for u in rng.uniform(0.75, 1.0, k).tolist()]
            ang = [(j + jit[j]) * (2 * math.pi / k) for j in range(k)]
            V = _hull(np.array([(rad[j] * math.cos(ang[j]), rad[j] * math.sin(ang[j])) for j in range(k)])).tolist()
        t = rng.uniform(-math.pi, math.pi)
        c, s = math.cos(t), math.sin(t)
        out.append([(x * c - y * s + cx, x * s + y * c + cy) for x, y in V])
    return out


@pytest.mark.parametrize("n, size, min_gap", [(12, (0.5, 1.5), 1.0), (6, (0.5, 1.2), 1.2)])  # the cluttered, dynamic layouts
def test_generate_equals_python_floats_bit_for_bit(n, size, min_gap):
    """No matrix product (BLAS kernels differ by CPU: FMA or not) nor numpy sin/cos (SIMD, chosen by CPU) in generate:
    its vertices equal the Python-float recomputation bit for bit (cleaning drops no vertex of these)."""
    checked = 0
    for seed in range(150):
        want = _generate_in_python_floats(n, size, seed, min_gap)
        if want is None:
            continue
        w = World.generate(n, size=size, seed=seed, min_gap=min_gap)
        assert len(w.obstacles) == len(want)
        for P, V in zip(w.obstacles, want):
            assert P.vertices.tobytes() == np.array(V, dtype=np.float64).tobytes(), (seed, P.vertices.tolist(), V)
        checked += 1
    assert checked >= 140


def test_extent_equals_python_floats_bit_for_bit():
    """_extent (the piano's gap) projects elementwise, not by a matrix product (BLAS kernels differ by CPU)."""
    for P in [robot_preset(name) for name in ROBOT_PRESETS] + [Polygon.regular(7, 0.4, phase=0.5), Polygon.regular(5, 0.4, phase=0.1)]:
        V = P.vertices.tolist()
        width = math.inf
        for i in range(len(V)):
            (ax, ay), (bx, by) = V[i], V[(i + 1) % len(V)]
            ex, ey = bx - ax, by - ay
            L = math.hypot(ex, ey)
            nx, ny = ey / L, -ex / L
            proj = [x * nx + y * ny for x, y in V]
            width = min(width, max(proj) - min(proj))
        assert _extent(P)[1] == width, V


def test_generate_infeasible_says_how_many_were_placed():
    with pytest.raises(InfeasibleError, match=r"placed at most \d+ of 200 obstacles"):
        World.generate(n_obstacles=200, seed=0, max_tries=20)
    with pytest.raises(InfeasibleError, match="does not fit"):
        World.generate(n_obstacles=1, size=(3, 3), bounds=(0, 0, 4, 4), min_gap=1.0)
    assert issubclass(InfeasibleError, PolyworldError)


@pytest.mark.parametrize(
    "kw, match",
    [({"n_obstacles": -1}, "n_obstacles"), ({"n_obstacles": 2.5}, "n_obstacles"), ({"size": (1.0, 0.5)}, "size"),
     ({"size": 3}, "size"), ({"min_gap": -1.0}, "min_gap"), ({"max_tries": 0}, "max_tries"), ({"bounds": (0, 0, -1, 1)}, "bounds")],
)
def test_generate_bad_arguments(kw, match):
    with pytest.raises(ValueError, match=match):
        World.generate(**kw)


# ============================================================================ files
def test_dict_round_trip_and_preset_by_name():
    w = World([SQUARE, ELL], bounds=(-1, -2, 9, 8), robot="triangle", name="mine")
    d = w.to_dict()
    assert d["robot"] == "triangle" and d["name"] == "mine" and d["bounds"] == [-1.0, -2.0, 9.0, 8.0]
    assert World.from_dict(json.loads(json.dumps(d))) == w
    custom = w.with_robot([(0.3, 0.0), (-0.2, 0.25), (-0.2, -0.25)])
    assert isinstance(custom.to_dict()["robot"], list)
    assert World.from_dict(custom.to_dict()) == custom


@pytest.mark.parametrize("suffix", [".json", ".toml"])
@pytest.mark.parametrize("name", LAYOUTS)
def test_save_load_round_trip(tmp_path, name, suffix):
    w = World.layout(name)
    p = w.save(tmp_path / f"w{suffix}")
    assert World.load(p) == w  # floats written with repr: exact
    assert resolve_world(str(p)) == w and resolve_world(p) == w


def test_save_load_custom_robot_and_shifted_coordinates(tmp_path):
    w = World([np.array(SQUARE) + 1e6], bounds=(1e6, 1e6, 1e6 + 10, 1e6 + 10), robot=[(0.1, 0.0), (0.0, 0.1), (-0.1, -0.1)])
    for suffix in (".json", ".toml"):
        assert World.load(w.save(tmp_path / f"s{suffix}")) == w


def test_hand_written_toml_and_json(tmp_path):
    (tmp_path / "a.toml").write_text(
        'name = "two boxes"\nbounds = [0, 0, 10, 10]\nrobot = "rod"\n\n[[obstacles]]\nvertices = [[2, 2], [3, 2], [3, 3], [2, 3]]\n'
        "\n[[obstacles]]\nvertices = [[6, 6], [8, 6], [7, 8]]\n"
    )
    w = World.load(tmp_path / "a.toml")
    assert w.name == "two boxes" and len(w.obstacles) == 2 and w.robot == robot_preset("rod")
    (tmp_path / "b.json").write_text(json.dumps({"bounds": [0, 0, 10, 10], "obstacles": [SQUARE, {"vertices": [[6, 6], [8, 6], [7, 8]]}]}))
    w2 = World.load(tmp_path / "b.json")
    assert w2.obstacles == w.obstacles and w2.robot == robot_preset("box") and w2.name == "custom"


@pytest.mark.parametrize(
    "data, match",
    [
        ({"bounds": [0, 0, 10, 10], "obstacle": []}, r"unknown key\(s\) \['obstacle'\]"),
        ({"obstacles": []}, "'bounds' is missing"),
        ({"bounds": [0, 0, 10]}, "key 'bounds'"),
        ({"bounds": [0, 0, 10, 10], "obstacles": [SQUARE, SQUARE, [[0, 0], [1, 1]]]}, r"key 'obstacles\[2\]'"),
        ({"bounds": [0, 0, 10, 10], "obstacles": [{"verts": SQUARE}]}, r"key 'obstacles\[0\]'"),
        ({"bounds": [0, 0, 10, 10], "obstacles": "none"}, "key 'obstacles'"),
        ({"bounds": [0, 0, 10, 10], "robot": "piano"}, "key 'robot'"),
        ({"bounds": [0, 0, 10, 10], "name": 3}, "key 'name'"),
        ([1, 2], "mapping"),
    ],
)
def test_bad_file_content_names_the_key(data, match):
    with pytest.raises(ValueError, match=match):
        World.from_dict(data)


def test_bad_files(tmp_path):
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(ValueError, match="not valid JSON"):
        World.load(tmp_path / "bad.json")
    (tmp_path / "bad.toml").write_text("bounds = [0, 0,")
    with pytest.raises(ValueError, match="not valid TOML"):
        World.load(tmp_path / "bad.toml")
    (tmp_path / "binary.json").write_bytes(b'{"bounds": [0, 0, 10, 10]}\xff\xfe')
    with pytest.raises(ValueError, match=r"binary\.json' is not a UTF-8 text file \(byte 26: b'\\xff'\)"):
        World.load(tmp_path / "binary.json")
    (tmp_path / "k.json").write_text(json.dumps({"bounds": [0, 0, 10, 10], "colour": "red"}))
    with pytest.raises(ValueError, match=r"k\.json.*'colour'"):
        World.load(tmp_path / "k.json")
    with pytest.raises(ValueError, match=r"\.json' or '\.toml'"):
        World.load(tmp_path / "w.yaml")
    with pytest.raises(ValueError, match=r"\.json' or '\.toml'"):
        World().save(tmp_path / "w.txt")
    with pytest.raises(FileNotFoundError):
        World.load(tmp_path / "missing.json")


# ============================================================================ resolve_world
def test_resolve_world_accepts_worlds_names_paths_and_robots(tmp_path):
    w = World([SQUARE])
    assert resolve_world(w) is w
    assert resolve_world(w, robot="rod") == w.with_robot("rod")
    assert resolve_world("maze") == World.layout("maze")
    assert resolve_world("maze", seed=4) == World.layout("maze", seed=4)
    assert resolve_world("piano", robot="box").robot == robot_preset("box")
    assert resolve_world("corridor", robot=Polygon.box(0.4, 0.2)).robot == Polygon.box(0.4, 0.2)
    assert resolve_world(w.to_dict()) == w
    p = w.save(tmp_path / "x.json")
    assert resolve_world(p, robot="triangle") == w.with_robot("triangle")


@pytest.mark.parametrize("bad", ["nowhere", "Maze", 3, None])
def test_resolve_world_unknown_names_the_value_and_choices(bad):
    with pytest.raises(ValueError, match=r"current value: .*\['empty', 'cluttered', 'corridor', 'maze', 'piano'\]"):
        resolve_world(bad)


def test_resolve_world_unknown_robot():
    with pytest.raises(ValueError, match=r"'tank'.*presets"):
        resolve_world("maze", robot="tank")


def test_public_namespace():
    assert pw.World is World
    assert pw.InfeasibleError is InfeasibleError


# ============================================================================ properties
from hypothesis import given  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@given(st.integers(0, 2**32 - 1), st.integers(0, 6), st.sampled_from(ROBOT_PRESETS))
def test_random_worlds_round_trip(seed, n, robot):
    rng = np.random.default_rng(seed)
    obs = [naive.random_simple_checked(rng, center=rng.uniform(1, 9, 2)) for _ in range(n)]
    w = World(obs, robot=robot, name=f"w{seed}")
    assert World.from_dict(json.loads(json.dumps(w.to_dict()))) == w
    assert len(w.packed.owner) >= n + 4 and set(w.packed.owner.tolist()) == set(range(n + 4))
