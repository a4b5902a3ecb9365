"""Packed polygon and polyhedron sets and the batched kernels, against single calls and tests/naive.py."""

from __future__ import annotations

import os
import pickle

import naive
import numpy as np
import pytest

import polyworld as pw
from polyworld.constants import length_scale
from polyworld.geometry import batch
from polyworld.geometry.batch import CLAIM_PAIRS, PolygonSet, PolyhedronSet, _run, batch_distance, batch_intersects, distances_to_set
from polyworld.geometry.polyhedron import _gjk3d

#: The 3D tests' xdist group, with tests/geometry/test_polyhedron.py's: one worker compiles the 3D
#: kernels on a cold cache (minutes; make test runs --dist loadgroup).
KERNELS_3D = pytest.mark.xdist_group("kernels3d")

SEED = 4242
L_SHAPE = pw.Polygon([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])


def simple(make, rng, **kw):
    """A random polygon that Polygon accepts (a guard: any draw it rejects is redrawn)."""
    while True:
        V = make(rng, **kw)
        try:
            return pw.Polygon(V)
        except pw.GeometryError:
            continue


def random_polygons(rng, n, convex_share=0.5, spread=3.0):
    out = []
    for _ in range(n):
        make = naive.random_convex if rng.uniform() < convex_share else naive.random_simple
        out.append(simple(make, rng, radius=rng.uniform(0.3, 1.5), center=rng.uniform(-spread, spread, 2)))
    return out


# ----------------------------------------------------------------- PolygonSet
def test_packing_layout():
    rng = np.random.default_rng(SEED)
    polys = random_polygons(rng, 40) + [L_SHAPE]
    S = PolygonSet(polys)
    assert len(S) == 41 and S.polygons == tuple(polys)
    assert S.part_offsets[0] == 0 and S.part_offsets[-1] == S.n_parts == len(S.owner)
    assert S.offsets[0] == 0 and S.offsets[-1] == len(S.vertices)
    assert S.vertices.dtype == np.float64 and S.vertices.flags.c_contiguous
    for arr in (S.offsets, S.owner, S.part_offsets):
        assert arr.dtype == np.int64
    for i, P in enumerate(polys):
        parts = P.convex_parts()
        ks = range(S.part_offsets[i], S.part_offsets[i + 1])
        assert len(ks) == len(parts)
        for k, part in zip(ks, parts):
            assert S.owner[k] == i
            np.testing.assert_array_equal(S.vertices[S.offsets[k] : S.offsets[k + 1]], part.vertices)
    assert S.n_parts > len(S)  # some polygons were split
    for arr in (S.vertices, S.offsets, S.owner, S.part_offsets):
        with pytest.raises(ValueError):
            arr[0] = 0


def test_indexing_repr_pickle():
    S = PolygonSet([pw.Polygon.box(1, 1), L_SHAPE, [(0, 0), (1, 0), (0, 1)]])
    assert S[1] is L_SHAPE and S[-1].vertices.tolist() == [[0, 0], [1, 0], [0, 1]]
    assert isinstance(S[1:], PolygonSet) and len(S[1:]) == 2
    assert list(S) == list(S.polygons)
    assert repr(S) == "PolygonSet(3 polygons, 4 convex parts, 15 vertices)"
    assert repr(PolygonSet([pw.Polygon.box(1, 1)])) == "PolygonSet(1 polygon, 1 convex part, 4 vertices)"
    T = pickle.loads(pickle.dumps(S))
    np.testing.assert_array_equal(T.vertices, S.vertices)
    np.testing.assert_array_equal(T.part_offsets, S.part_offsets)
    assert PolygonSet(S).polygons == S.polygons


@pytest.mark.parametrize(
    "bad, match",
    [
        ([], "at least one polygon"),
        ((), "at least one polygon"),
        ([pw.Polygon.box(1, 1), "square"], r"polygons\[1\]"),
        ([pw.Polygon.box(1, 1), None], r"polygons\[1\]"),
        ([pw.Polygon.box(1, 1), 3.0], r"polygons\[1\]"),
        ([pw.Polygon.box(1, 1), pw.Polygon.box(2, 2), [(0, 0), (1, np.nan), (0, 1)]], r"polygons\[2\].*finite"),
        ([[(0, 0), (1, 0)]], r"polygons\[0\]"),
        (5, "sequence of Polygons"),
    ],
)
def test_bad_sets_raise(bad, match):
    with pytest.raises(pw.GeometryError, match=match):
        PolygonSet(bad)


# ----------------------------------------------------------------- batch_distance
def test_batch_distance_equals_single_calls_and_naive():
    rng = np.random.default_rng(SEED + 1)
    As = random_polygons(rng, 400)
    Bs = random_polygons(rng, 400)
    d = batch_distance(As, Bs)
    single = np.array([pw.distance(a, b) for a, b in zip(As, Bs)])
    np.testing.assert_array_equal(d, single)
    ref = np.array([naive.polygon_distance_vec(a.vertices, b.vertices) for a, b in zip(As, Bs)])
    np.testing.assert_allclose(d, ref, atol=1e-9, rtol=0)
    assert 0 < np.count_nonzero(d == 0) < 400


def test_batch_distance_broadcasts():
    rng = np.random.default_rng(SEED + 2)
    Bs = PolygonSet(random_polygons(rng, 50))
    A = L_SHAPE
    want = np.array([pw.distance(A, b) for b in Bs])
    np.testing.assert_array_equal(batch_distance(A, Bs), want)
    np.testing.assert_array_equal(batch_distance([A], Bs), want)
    np.testing.assert_array_equal(batch_distance(Bs, A), np.array([pw.distance(b, A) for b in Bs]))
    assert batch_distance(A, A.vertices).tolist() == [0.0]
    with pytest.raises(pw.GeometryError, match="As has 3 polygons and Bs has 50"):
        batch_distance(Bs[:3], Bs)


def test_convex_fast_path_equals_part_pair_kernel():
    """All-convex sets take the flat kernel; it must equal the general part-pair kernel."""
    rng = np.random.default_rng(SEED + 6)
    As = PolygonSet(random_polygons(rng, 300, convex_share=1.0))
    Bs = PolygonSet(random_polygons(rng, 300, convex_share=1.0))
    assert As.n_parts == len(As) and Bs.n_parts == len(Bs)
    for SA, SB, n in ((As, Bs, 300), (As[:1], Bs, 300), (As, Bs[:1], 300)):
        fast = np.empty(n)
        general = np.empty(n)
        _run(batch._batch_distance_convex, False, SA.vertices, SA.offsets, SB.vertices, SB.offsets, int(len(SA) > 1),
             int(len(SB) > 1), fast)
        _run(batch._batch_distance, False, SA.vertices, SA.offsets, SA.part_offsets, SB.vertices, SB.offsets, SB.part_offsets,
             general)
        np.testing.assert_array_equal(fast, general)
        np.testing.assert_array_equal(fast, batch_distance(SA, SB))
        hit_fast = np.empty(n, dtype=np.bool_)
        hit_general = np.empty(n, dtype=np.bool_)
        _run(batch._batch_intersects_convex, False, SA.vertices, SA.offsets, SB.vertices, SB.offsets, int(len(SA) > 1),
             int(len(SB) > 1), hit_fast)
        _run(batch._batch_intersects, False, SA.vertices, SA.offsets, SA.part_offsets, SB.vertices, SB.offsets,
             SB.part_offsets, hit_general)
        np.testing.assert_array_equal(hit_fast, hit_general)
        assert 0 < hit_fast.sum() < n


def test_batch_distance_parallel_equals_serial():
    """Threads claim runs of CLAIM_PAIRS pairs: batches over several runs, not a multiple of it, give the serial results."""
    rng = np.random.default_rng(SEED + 3)
    n = 2 * CLAIM_PAIRS + 37
    for share in (0.5, 1.0):  # the part-pair kernels and the all-convex flat kernels
        As = PolygonSet(random_polygons(rng, n, convex_share=share))
        Bs = PolygonSet(random_polygons(rng, n, convex_share=share))
        np.testing.assert_array_equal(batch_distance(As, Bs, parallel=True), batch_distance(As, Bs, parallel=False))
        np.testing.assert_array_equal(
            batch_intersects(As, Bs, parallel=True), batch_intersects(As, Bs, parallel=False)
        )


def test_batch_distance_degenerate_pairs():
    sq = pw.Polygon.box(1, 1, center=(0.5, 0.5))
    Bs = [
        pw.Polygon.box(1, 1, center=(1.5, 1.5)),  # corner touch
        pw.Polygon.box(1, 1, center=(1.5, 0.5)),  # edge touch
        pw.Polygon.box(1, 3, center=(1.5 + 1e-9, 0.2)),  # parallel edges 1e-9 apart
        sq,  # identical
        pw.Polygon.box(0.1, 0.1, center=(0.5, 0.5)),  # inside
        pw.Polygon([(3, 0), (3.001, 0), (3.0005, 1)]),  # an edge 1e-3 long
    ]
    d = batch_distance(sq, Bs)
    np.testing.assert_allclose(d, [0, 0, 1e-9, 0, 0, 2.0], atol=1e-14, rtol=0)
    shift = (1e6, -1e6)
    d_far = batch_distance(sq.translated(shift), [b.translated(shift) for b in Bs])
    np.testing.assert_allclose(d_far, d, atol=1e-6, rtol=0)


# ----------------------------------------------------------------- batch_intersects
def test_batch_intersects_equals_single_calls_and_naive():
    rng = np.random.default_rng(SEED + 4)
    As = random_polygons(rng, 300)
    Bs = random_polygons(rng, 300)
    hit = batch_intersects(As, Bs)
    assert hit.dtype == np.bool_
    np.testing.assert_array_equal(hit, [pw.intersects(a, b) for a, b in zip(As, Bs)])
    ref = np.array([naive.polygons_intersect(a.vertices, b.vertices) for a, b in zip(As, Bs)])
    np.testing.assert_array_equal(hit, ref)
    # The contact test and GJK agree away from touching.
    d = batch_distance(As, Bs)
    clear = (d == 0) | (d > 1e-7)
    np.testing.assert_array_equal(hit[clear], (d == 0)[clear])


def test_batch_intersects_touching_and_broadcast():
    sq = pw.Polygon.box(1, 1, center=(0.5, 0.5))
    Bs = [
        pw.Polygon.box(1, 1, center=(1.5, 1.5)),
        pw.Polygon.box(1, 1, center=(1.5, 0.5)),
        pw.Polygon.box(1, 1, center=(1.5 + 1e-6, 0.5)),
        L_SHAPE.translated((0.5, 0.5)),
    ]
    assert batch_intersects(sq, Bs).tolist() == [True, True, False, True]
    assert batch_intersects(Bs, sq).tolist() == [True, True, False, True]
    with pytest.raises(pw.GeometryError, match="As has 4 polygons and Bs has 2"):
        batch_intersects(Bs, Bs[:2])


# ----------------------------------------------------------------- distances_to_set
def test_distances_to_set_matches_distance_with_pose():
    rng = np.random.default_rng(SEED + 5)
    mixed = PolygonSet(random_polygons(rng, 60, spread=5.0))
    convex = PolygonSet(random_polygons(rng, 60, convex_share=1.0, spread=5.0))  # the flat path
    for robot, obstacles in ((pw.Polygon.regular(5, 0.5), mixed), (L_SHAPE, mixed), (L_SHAPE, convex)):
        for _ in range(10):
            pose = (rng.uniform(-4, 4), rng.uniform(-4, 4), rng.uniform(-3, 3))
            d, pa, pb = distances_to_set(robot, obstacles, pose=pose, return_points=True)
            want = np.array([pw.distance(robot, o, pose=pose) for o in obstacles])
            np.testing.assert_allclose(d, want, atol=1e-12, rtol=0)
            np.testing.assert_allclose(np.hypot(*(pb - pa).T), d, atol=1e-12)
            placed = naive.transform(robot.vertices, pose)
            for i in range(len(obstacles)):
                assert naive.point_polygon_distance(pa[i], placed) <= 1e-9
                assert naive.point_polygon_distance(pb[i], obstacles[i].vertices) <= 1e-9
            np.testing.assert_array_equal(distances_to_set(robot, obstacles, pose=pose), d)


def test_distances_to_set_errors():
    S = PolygonSet([pw.Polygon.box(1, 1)])
    with pytest.raises(pw.GeometryError, match="finite"):
        distances_to_set(pw.Polygon.box(1, 1), S, pose=(np.inf, 0, 0))
    with pytest.raises(pw.GeometryError, match="finite"):
        distances_to_set([(0, 0), (1, np.nan), (0, 1)], S)
    with pytest.raises(pw.GeometryError, match="at least one polygon"):
        distances_to_set(pw.Polygon.box(1, 1), [])


# ----------------------------------------------------------------- 3D: PolyhedronSet
def random_polyhedra(rng, n, spread=2.0, k=None):
    """n random convex polyhedra (hulls of 4-10 points on a shell), centres in a cube."""
    return [
        pw.Polyhedron(
            naive.random_convex_points_3d(
                rng, k if k is not None else int(rng.integers(4, 11)),
                radius=rng.uniform(0.3, 1.5), center=rng.uniform(-spread, spread, 3),
            )
        )
        for _ in range(n)
    ]


@KERNELS_3D
def test_polyhedron_set_layout_repr_pickle():
    rng = np.random.default_rng(SEED + 10)
    polys = random_polyhedra(rng, 30) + [pw.Polyhedron.box(1, 1, 1, center=(-2e5, 3, 0))]
    S = PolyhedronSet(polys)
    assert len(S) == 31 and S.polyhedra == tuple(polys) and list(S) == polys
    assert S.offsets[0] == 0 and S.offsets[-1] == len(S.vertices)
    assert S.vertices.dtype == np.float64 and S.vertices.flags.c_contiguous and S.vertices.shape[1] == 3
    assert S.offsets.dtype == np.int64 and S.scales.dtype == np.float64
    for i, P in enumerate(polys):
        np.testing.assert_array_equal(S.vertices[S.offsets[i] : S.offsets[i + 1]], P.vertices)
        assert S.scales[i] == length_scale(P.vertices)
    assert S.scales[-1] == 2e5 + 0.5
    for arr in (S.vertices, S.offsets, S.scales):
        with pytest.raises(ValueError):
            arr[0] = 0
    assert S[3] is polys[3] and isinstance(S[1:4], PolyhedronSet) and len(S[1:4]) == 3
    assert repr(S) == f"PolyhedronSet(31 polyhedra, {len(S.vertices)} vertices)"
    assert repr(PolyhedronSet(polys[0])) == f"PolyhedronSet(1 polyhedron, {len(polys[0])} vertices)"
    T = pickle.loads(pickle.dumps(S))
    np.testing.assert_array_equal(T.vertices, S.vertices)
    np.testing.assert_array_equal(T.scales, S.scales)
    assert PolyhedronSet(S).polyhedra == S.polyhedra
    # point arrays are hulled: interior and repeated points dropped
    cube = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    U = PolyhedronSet([cube + [(0.5, 0.5, 0.5), (0, 0, 0)]])
    assert len(U.vertices) == 8


@pytest.mark.parametrize(
    "bad, match",
    [
        ([], "at least one polyhedron"),
        ([pw.Polyhedron.box(1, 1, 1), "cube"], r"polyhedra\[1\]"),
        ([pw.Polyhedron.box(1, 1, 1), None], r"polyhedra\[1\]"),
        ([pw.Polyhedron.tetrahedron(), [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)]], r"polyhedra\[1\].*coplanar"),
        ([[(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, np.nan)]], r"polyhedra\[0\].*finite"),
        (7, "sequence of Polyhedra"),
    ],
)
def test_bad_polyhedron_sets_raise(bad, match):
    with pytest.raises(pw.GeometryError, match=match):
        PolyhedronSet(bad)


@KERNELS_3D
def test_mixing_2d_and_3d_is_a_clear_error():
    S2 = PolygonSet([pw.Polygon.box(1, 1)])
    S3 = PolyhedronSet([pw.Polyhedron.box(1, 1, 1)])
    for f in (batch_distance, batch_intersects):
        with pytest.raises(pw.GeometryError, match=r"As holds 2D polygons \(PolygonSet\) and Bs holds 3D polyhedra"):
            f(S2, S3)
        with pytest.raises(pw.GeometryError, match=r"As holds 3D polyhedra \(PolyhedronSet\) and Bs holds 2D polygons"):
            f([pw.Polyhedron.box(1, 1, 1)], pw.Polygon.box(1, 1))
    with pytest.raises(pw.GeometryError, match="As has 3 polyhedra and Bs has 2"):
        batch_distance(PolyhedronSet([pw.Polyhedron.box(1, 1, 1)] * 3), [pw.Polyhedron.box(1, 1, 1)] * 2)


# ----------------------------------------------------------------- 3D: batch queries
@KERNELS_3D
def test_batch_distance_3d_equals_single_calls_and_naive():
    rng = np.random.default_rng(SEED + 11)
    As = random_polyhedra(rng, 300, spread=0.6)
    Bs = random_polyhedra(rng, 300, spread=0.6)
    d = batch_distance(As, Bs)
    single = np.array([pw.distance(a, b) for a, b in zip(As, Bs)])
    np.testing.assert_array_equal(d, single)  # bit for bit
    np.testing.assert_array_equal(d, [_gjk3d(a.vertices.copy(), b.vertices.copy())[0] for a, b in zip(As, Bs)])
    sep = over = 0
    for a, b, di in zip(As, Bs, d):
        sat = naive.sat_overlap_3d(a.vertices, b.vertices)
        if sat < -1e-9:
            assert di == pytest.approx(naive.hull_distance_3d(a.vertices, b.vertices), abs=1e-9, rel=0)
            sep += 1
        elif sat > 1e-9:
            assert di == 0.0
            over += 1
    assert sep >= 60 and over >= 60
    hit = batch_intersects(As, Bs)
    assert hit.dtype == np.bool_
    np.testing.assert_array_equal(hit, d == 0.0)


@KERNELS_3D
def test_batch_3d_broadcasts_and_parallel_equals_serial():
    rng = np.random.default_rng(SEED + 12)
    Bs = PolyhedronSet(random_polyhedra(rng, 200))
    A = Bs[0]
    want = np.array([pw.distance(A, b) for b in Bs])
    np.testing.assert_array_equal(batch_distance(A, Bs), want)
    np.testing.assert_array_equal(batch_distance([A], Bs), want)
    np.testing.assert_array_equal(batch_distance(Bs, A), [pw.distance(b, A) for b in Bs])
    np.testing.assert_array_equal(batch_distance(A.vertices, Bs), want)  # a (k, 3) array is one polyhedron
    As = PolyhedronSet(random_polyhedra(rng, 200))
    np.testing.assert_array_equal(batch_distance(As, Bs, parallel=True), batch_distance(As, Bs))
    np.testing.assert_array_equal(batch_intersects(As, Bs, parallel=True), batch_intersects(As, Bs))
    np.testing.assert_array_equal(batch_intersects(Bs, A), batch_distance(Bs, A) == 0.0)


@KERNELS_3D
def test_batch_3d_degenerate_pairs():
    C = pw.Polyhedron.box(1, 1, 1)
    cube = [(x, y, z) for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)]
    Bs = [
        C.transformed(translation=(1, 0, 0)),  # face to face, touching
        C.transformed(translation=(1, 1, 0)),  # edge to edge, touching
        C.transformed(translation=(1, 1, 1)),  # corner to corner, touching
        C.transformed(translation=(1 + 1e-9, 0.3, 0)),  # parallel faces 1e-9 apart
        C,  # identical
        pw.Polyhedron.box(0.1, 0.2, 0.3),  # inside
        pw.Polyhedron.box(5, 5, 5),  # containing
        pw.Polyhedron(cube + cube + [(0.5, 0.5, 0.5 + 1e-14)] + [(2.5, 0, 0)]),  # duplicates, a near-duplicate
        pw.Polyhedron.tetrahedron(1.0, center=(3, 0, 0)),  # apart along x
    ]
    gap_tet = 3 - 1 / (2 * 2**0.5) - 0.5  # nearest tetrahedron vertex to the face x = 0.5
    want = [0, 0, 0, 1e-9, 0, 0, 0, 0, gap_tet]
    d = batch_distance(C, Bs)
    np.testing.assert_allclose(d, want, atol=1e-14, rtol=0)
    assert batch_intersects(C, Bs).tolist() == [True, True, True, False, True, True, True, True, False]
    np.testing.assert_array_equal(d, [pw.distance(C, b) for b in Bs])
    # far from the origin: the same gaps, to the round-off of coordinates near 1e5
    t = np.array([1e5, -1e5, 1e5])
    far = batch_distance(C.transformed(translation=t), [b.transformed(translation=t) for b in Bs])
    np.testing.assert_allclose(far, want, atol=1e-9, rtol=0)
    np.testing.assert_array_equal(far, [pw.distance(C.transformed(translation=t), b.transformed(translation=t)) for b in Bs])


@pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="the flags belong to compiled kernels")
@KERNELS_3D
def test_batch_3d_kernels_allocate_nothing():
    """Compiled without numba's reference counting: such a kernel cannot allocate (numba
    refuses to compile an allocation without NRT), so no pair allocates."""
    for k in (batch._batch_distance3d, batch._batch_intersects3d, _gjk3d):
        assert k.targetoptions.get("_nrt") is False
        assert k.targetoptions.get("error_model") == "numpy"
