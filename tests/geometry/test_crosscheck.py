"""Cross-check against pymunk (polyworld.geometry.crosscheck): contact test and GJK vs Chipmunk."""

from __future__ import annotations

import gc
import math

import naive
import numpy as np
import pymunk
import pytest

from polyworld import GeometryError, Polygon, distance, intersects
from polyworld.constants import TOUCH_BAND
from polyworld.geometry.crosscheck import (
    CrossCheck,
    check_many,
    compare,
    pymunk_intersects,
    pymunk_point_distance,
    random_convex,
    random_simple,
    to_pymunk,
)

SQ = Polygon.box(1, 1)


# ---------------------------------------------------------------------- pymunk pitfalls
def test_pymunk_shapes_collide_raises_for_apart_shapes():
    # The pitfall crosscheck works around (pymunk 7.4): no contact -> AssertionError.
    b1, b2 = pymunk.Body(body_type=pymunk.Body.KINEMATIC), pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    s1 = pymunk.Poly(b1, [(0, 0), (1, 0), (1, 1), (0, 1)])
    s2 = pymunk.Poly(b2, [(0, 0), (1, 0), (1, 1), (0, 1)])
    b2.position = (3, 0)
    s1.cache_bb()
    s2.cache_bb()
    with pytest.raises(AssertionError):
        s1.shapes_collide(s2)


def test_to_pymunk_keeps_body_alive_and_places_parts():
    P = Polygon(naive.LETTERS["U"])
    parts = to_pymunk(P, pose=(5.0, -1.0, math.pi / 2))
    gc.collect()
    assert len(parts) == len(P.convex_parts())
    assert all(s.body is parts.body for s in parts)  # the weak reference still resolves
    assert parts.body.position == (5.0, -1.0) and parts.body.angle == math.pi / 2
    for s, part in zip(parts, P.convex_parts()):
        assert isinstance(s, pymunk.Poly) and s.radius == 0.0
        # pymunk keeps its own hull of the points: the same vertices, its own start.
        assert sorted(tuple(v) for v in s.get_vertices()) == sorted(map(tuple, part.vertices.tolist()))
    # Bounding boxes are cached at the pose: their union is the placed polygon's box.
    W = P.transformed((5.0, -1.0, math.pi / 2))
    lo = (min(s.bb.left for s in parts), min(s.bb.bottom for s in parts))
    hi = (max(s.bb.right for s in parts), max(s.bb.top for s in parts))
    np.testing.assert_allclose(lo + hi, W.bounds, atol=1e-12)
    parts.move((0, 0, 0))
    assert min(s.bb.left for s in parts) == pytest.approx(0.0, abs=1e-12)


def test_to_pymunk_errors():
    with pytest.raises(GeometryError, match=r"^polygon: a polygon needs at least three"):
        to_pymunk([(0, 0), (1, 0)])
    with pytest.raises(GeometryError, match=r"pose \(current value: \(1, 2\)\)"):
        to_pymunk(SQ, (1, 2))


# ---------------------------------------------------------------------- pymunk_intersects
def test_pymunk_intersects_hand_worked():
    assert pymunk_intersects(SQ, SQ, (0.5, 0.25, 0.3))
    assert not pymunk_intersects(SQ, SQ, (1.5, 0, 0))
    assert not pymunk_intersects(SQ, SQ, (10, 10, 0))  # bounding boxes apart
    assert not pymunk_intersects(SQ, SQ, (1.0 + 1e-9, 0, 0))
    # Rotated by 45 degrees: corner reaches sqrt(2)/2 from the centre.
    h = math.sqrt(2) / 2
    assert pymunk_intersects(SQ, SQ, (0.5 + h - 1e-6, 0, math.pi / 4))
    assert not pymunk_intersects(SQ, SQ, (0.5 + h + 1e-6, 0, math.pi / 4))


def test_pymunk_intersects_uses_convex_parts_not_hull():
    # A small square inside the U's notch touches nothing; a radius-0 pymunk Poly of
    # the whole U would be its convex hull and report a collision.
    U = Polygon(naive.LETTERS["U"])
    small = Polygon.box(0.5, 0.5, center=(1.5, 2.0))
    assert not pymunk_intersects(U, small) and not intersects(U, small)
    hull = pymunk.Poly(pymunk.Body(body_type=pymunk.Body.KINEMATIC), [tuple(v) for v in U.vertices])
    assert len(hull.get_vertices()) == 4  # pymunk took the hull
    # The pose places the first shape: the U moved down keeps the square in its notch.
    assert not pymunk_intersects(U, small, (0, -0.8, 0)) and not intersects(U, small, (0, -0.8, 0))
    # The square moved down 0.8 sinks 0.05 into the notch floor (y = 1).
    assert pymunk_intersects(small, U, (0, -0.8, 0)) and intersects(small, U, (0, -0.8, 0))
    assert compare(small, U, (0, -0.8, 0)).distance == pytest.approx(-0.05)


# ---------------------------------------------------------------------- point distances
@pytest.mark.parametrize("seed", range(6))
def test_point_distance_vs_naive(seed):
    rng = np.random.default_rng(seed)
    P = random_simple(rng) if seed % 2 else random_convex(rng)
    pose = (float(rng.uniform(-2, 2)), float(rng.uniform(-2, 2)), float(rng.uniform(-3, 3)))
    W = P.transformed(pose).vertices
    for p in rng.uniform(-4, 4, (40, 2)):
        d = pymunk_point_distance(P, p, pose)
        ref = naive.point_polygon_distance(p, W)
        if ref > 0:
            assert d == pytest.approx(ref, rel=1e-9, abs=1e-12)
            # Against polyworld's GJK: a point-like triangle 1e-9 across at p.
            tiny = Polygon(p + 1e-9 * np.array([(0, 0), (1, 0), (0, 1)]))
            assert distance(P, tiny, pose) == pytest.approx(ref, abs=2e-9)
        else:
            assert d <= 0.0
            if P.is_convex:  # depth = distance to the boundary
                depth = min(naive.point_segment_distance(p, W[i], W[(i + 1) % len(W)]) for i in range(len(W)))
                assert -d == pytest.approx(depth, rel=1e-9, abs=1e-12)


def test_point_distance_hand_worked_and_errors():
    sq = Polygon.box(2, 2)
    assert pymunk_point_distance(sq, (3, 0)) == pytest.approx(2.0)
    assert pymunk_point_distance(sq, (0.5, 0)) == pytest.approx(-0.5)
    assert pymunk_point_distance(sq, (2, 2)) == pytest.approx(math.sqrt(2))
    assert pymunk_point_distance(sq, (1, 0)) == pytest.approx(0.0, abs=1e-15)
    with pytest.raises(GeometryError, match=r"point \(current value: \(1, 2, 3\)\) must be two finite numbers"):
        pymunk_point_distance(sq, (1, 2, 3))
    with pytest.raises(GeometryError, match=r"must be two finite numbers"):
        pymunk_point_distance(sq, (np.nan, 0))


# ---------------------------------------------------------------------- compare
def test_compare_hand_worked():
    c = compare(SQ, SQ, (0.5, 0, 0))
    assert isinstance(c, CrossCheck)
    assert c.ours and c.theirs and c.agree and c.ok and c.distance == pytest.approx(-0.5)
    assert not c.within_band and c.consistent
    c = compare(SQ, SQ, (1.25, 0, 0))
    assert (c.ours, c.theirs, c.agree, c.ok) == (False, False, True, True)
    assert c.distance == pytest.approx(0.25)
    c = compare(SQ, SQ, (1.0, 1.0, 0.0))  # touching at a corner
    assert c.ours and c.within_band and c.ok and c.distance == 0.0


def test_compare_band_and_errors():
    c = compare(SQ, SQ, (1.0 + 1e-9, 0, 0), band=0.0)
    assert not c.ours and not c.theirs and c.ok
    with pytest.raises(GeometryError, match=r"band \(current value: -1.0\) must be a finite number >= 0"):
        compare(SQ, SQ, None, band=-1.0)
    with pytest.raises(GeometryError, match=r"^A: "):
        compare([(0, 0)], SQ)


def test_compare_flags_a_disagreement():
    # ok is False when the verdicts differ outside the band (constructed directly).
    bad = CrossCheck(ours=True, theirs=False, distance=0.1, within_band=False, agree=False, consistent=False)
    assert not bad.ok
    fine = CrossCheck(ours=True, theirs=False, distance=1e-12, within_band=True, agree=False, consistent=True)
    assert fine.ok


def test_random_generators():
    rng = np.random.default_rng(0)
    for _ in range(50):
        C = random_convex(rng)
        assert C.is_convex and 3 <= C.n <= 9
        S = random_simple(rng, scale=2.0)
        assert 4 <= S.n <= 11 and np.max(np.hypot(*S.vertices.T)) <= 2.0
    assert random_convex(rng, n=12).n == 12
    P = random_convex(np.random.default_rng(1), pose=(10, 0, 0))
    np.testing.assert_allclose(P.vertices, random_convex(np.random.default_rng(1)).vertices + [10, 0], atol=1e-12)
    with pytest.raises(GeometryError, match=r"must be at least 3"):
        random_convex(rng, n=2)


# ---------------------------------------------------------------------- many pairs
def _assert_summary(s, n):
    assert s.n == n
    assert s.ok, f"{len(s.failures)} disagreements outside the band, first: {s.failures[0][2:]}"
    assert s.agree + (s.n - s.agree) == s.n and s.disagree_in_band == s.n - s.agree
    # Many pairs are near touching on purpose, and both verdicts occur.
    assert s.within_band >= 0.3 * n
    assert 0.2 * n <= s.intersecting <= 0.8 * n
    # Measured: pymunk departs from polyworld only within ~1e-11 of touching (polyworld
    # counts touching within REL_EPS * s; pymunk misses some exact or round-off
    # touching contacts); far inside TOUCH_BAND.
    assert s.max_disagreement_distance <= 1e-10 < TOUCH_BAND


@pytest.mark.parametrize("convex", [True, False])
def test_check_many_quick(convex):
    s = check_many(123, 300, convex=convex)
    _assert_summary(s, 300)


@pytest.mark.slow
@pytest.mark.parametrize("convex", [True, False])
def test_check_many_10000_pairs(convex):
    # 2 x 6000 = 12,000 random pairs (~35 s on a loaded 2-core machine, hence slow).
    s = check_many(np.random.default_rng(2026 + convex), 6000, convex=convex)
    _assert_summary(s, 6000)


def test_check_many_far_from_origin():
    # Coordinates about 1e3: round-off grows, the band still covers it.
    rng = np.random.default_rng(9)
    worst = 0.0
    for _ in range(100):
        A = random_convex(rng)
        B = random_convex(rng, pose=(1e3 + rng.uniform(-1, 1), -1e3 + rng.uniform(-1, 1), rng.uniform(-3, 3)))
        q = (1e3 + rng.uniform(-2, 2), -1e3 + rng.uniform(-2, 2), rng.uniform(-3, 3))
        c = compare(A, B, q)
        assert c.ok
        if not c.agree:
            worst = max(worst, abs(c.distance))
    assert worst <= 1e-9


def test_check_many_deterministic_and_errors():
    a = check_many(7, 30, convex=False)
    b = check_many(np.random.default_rng(7), 30, convex=False)
    assert (a.agree, a.within_band, a.intersecting) == (b.agree, b.within_band, b.intersecting)
    assert check_many(0, 0).n == 0
    with pytest.raises(GeometryError, match=r"n \(current value: -1\) must be an integer >= 0"):
        check_many(0, -1)
