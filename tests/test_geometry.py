from __future__ import annotations

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString

from helpers import reference_clip
from trailtr_pl.geometry import (
    clip_polylines_to_rect,
    cumulative_length,
    point_segment_distance,
    polyline_length,
    resample_polyline,
    resample_polylines,
    sample_polylines,
    wrap_angle,
)


def _random_polyline(rng: np.random.Generator, k: int) -> np.ndarray:
    return np.cumsum(rng.normal(size=(k, 2)) * 3.0, axis=0)


def _reference_point_at(points: np.ndarray, s: float) -> np.ndarray:
    """Walk the segments one by one until arc length s is reached."""
    walked = 0.0
    for a, b in zip(points[:-1], points[1:], strict=True):
        seg = float(np.hypot(*(b - a)))
        if walked + seg >= s and seg > 0:
            return a + (s - walked) / seg * (b - a)
        walked += seg
    return points[-1]


def test_length_helpers_match_shapely():
    rng = np.random.default_rng(0)
    for _ in range(20):
        p = _random_polyline(rng, int(rng.integers(2, 12)))
        assert polyline_length(p) == pytest.approx(LineString(p).length)
        assert cumulative_length(p)[-1] == pytest.approx(LineString(p).length)
        assert cumulative_length(p)[0] == 0.0
    assert polyline_length(np.array([[1.0, 2.0]])) == 0.0


def test_wrap_angle_range_and_identity():
    a = np.linspace(-20, 20, 1001)
    w = wrap_angle(a)
    assert np.all(w > -np.pi) and np.all(w <= np.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(a), atol=1e-12)
    assert wrap_angle(np.array(-np.pi)) == pytest.approx(np.pi)


def test_resample_straight_line_is_exact():
    line = np.array([[0.0, 0.0], [3.0, 0.0], [10.0, 0.0]])
    out = resample_polyline(line, 11)
    np.testing.assert_allclose(out, np.stack([np.arange(11.0), np.zeros(11)], axis=1), atol=1e-12)


def test_resample_equal_spacing_and_endpoints_match_reference():
    rng = np.random.default_rng(1)
    polys = [_random_polyline(rng, int(rng.integers(2, 9))) for _ in range(15)]
    polys.append(np.array([[1.0, 1.0], [1.0, 1.0], [4.0, 5.0], [4.0, 5.0]]))  # duplicate vertices
    batch = resample_polylines(polys, 20)
    assert batch.shape == (len(polys), 20, 2)
    for p, out in zip(polys, batch, strict=True):
        np.testing.assert_array_equal(out[0], p[0])
        np.testing.assert_array_equal(out[-1], p[-1])
        total = LineString(p).length
        ref = np.array([_reference_point_at(p, s) for s in np.linspace(0, total, 20)])
        np.testing.assert_allclose(out, ref, atol=1e-9)
        np.testing.assert_allclose(resample_polyline(p, 20), out)


def test_resample_degenerate_polylines():
    single = np.array([[2.0, 3.0]])
    np.testing.assert_array_equal(resample_polyline(single, 5), np.repeat(single, 5, axis=0))
    assert resample_polylines([], 7).shape == (0, 7, 2)
    with pytest.raises(ValueError):
        resample_polyline(single, 1)


def test_sample_polylines_weights_and_headings():
    line = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 5.0]])
    s = sample_polylines([line, np.array([[0.0, 0.0], [0.0, -0.5]])], 1.0)
    assert s.weight[s.owner == 0].sum() == pytest.approx(15.0)
    assert (s.owner == 0).sum() == 15 and (s.owner == 1).sum() == 1
    first = s.xy[s.owner == 0]
    np.testing.assert_allclose(first[0], [0.5, 0.0])
    np.testing.assert_allclose(first[-1], [10.0, 4.5])
    np.testing.assert_allclose(s.heading[s.owner == 0][:10], 0.0)
    np.testing.assert_allclose(s.heading[s.owner == 0][10:], np.pi / 2)
    np.testing.assert_allclose(s.heading[s.owner == 1], -np.pi / 2)


def test_clip_matches_shapely_on_random_polylines():
    rng = np.random.default_rng(2)
    rect = (-10.0, -5.0, 10.0, 5.0)
    polys = []
    for _ in range(60):
        p = _random_polyline(rng, int(rng.integers(2, 15)))
        polys.append(p - p.mean(axis=0))
    clipped = clip_polylines_to_rect(polys, xmin=rect[0], ymin=rect[1], xmax=rect[2], ymax=rect[3])
    for i, p in enumerate(polys):
        ours = [q for q, o in zip(clipped.points, clipped.owner, strict=True) if o == i]
        ref = reference_clip(p, rect)
        assert len(ours) == len(ref)
        for q, r in zip(ours, ref, strict=True):
            np.testing.assert_allclose(q, r, atol=1e-9)
        np.testing.assert_allclose(
            clipped.length[clipped.owner == i], [LineString(r).length for r in ref], atol=1e-9
        )
        if ours:
            assert clipped.has_start[clipped.owner == i][0] == np.allclose(ours[0][0], p[0])
            assert clipped.has_end[clipped.owner == i][-1] == np.allclose(ours[-1][-1], p[-1])


def test_clip_reentry_gives_two_pieces_with_flags():
    u_shape = np.array([[-5.0, 0.0], [20.0, 0.0], [20.0, 3.0], [-20.0, 3.0]])
    c = clip_polylines_to_rect([u_shape], xmin=-10, ymin=-5, xmax=10, ymax=5)
    assert len(c.points) == 2
    np.testing.assert_allclose(c.points[0], [[-5, 0], [10, 0]])
    np.testing.assert_allclose(c.points[1], [[10, 3], [-10, 3]])
    assert c.has_start.tolist() == [True, False]
    assert c.has_end.tolist() == [False, False]
    inside = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]])
    c2 = clip_polylines_to_rect([u_shape, inside], xmin=-10, ymin=-5, xmax=10, ymax=5)
    assert c2.owner.tolist() == [0, 0, 1]
    assert c2.has_start[2] and c2.has_end[2]
    np.testing.assert_allclose(c2.points[2], inside)


def test_clip_drops_boundary_touch_and_outside():
    corner_touch = np.array([[-20.0, 15.0], [-10.0, 5.0], [-20.0, -5.0]])
    far = np.array([[50.0, 50.0], [60.0, 60.0]])
    c = clip_polylines_to_rect([corner_touch, far], xmin=-10, ymin=-5, xmax=10, ymax=5)
    assert c.points == []


def test_point_segment_distance_matches_shapely():
    rng = np.random.default_rng(3)
    p, a, b = rng.normal(size=(3, 50, 2)) * 4
    b[0] = a[0]  # zero-length segment
    ours = point_segment_distance(p, a, b)
    ref = [
        shapely.Point(pi).distance(LineString([ai, bi]) if not np.allclose(ai, bi) else shapely.Point(ai))
        for pi, ai, bi in zip(p, a, b, strict=True)
    ]
    np.testing.assert_allclose(ours, ref, atol=1e-12)
