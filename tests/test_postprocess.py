"""Post-processing of predicted lines (Chamfer NMS, trail support, ridge snapping, spacing and tile
rescoring), against plain loops over their definitions."""

from __future__ import annotations

import pytest
import torch

from trailtr_pl.model.postprocess import (
    chamfer_nms,
    densify,
    normalise_by_tile_max,
    pairwise_chamfer,
    rescore_spacing,
    spacing_unevenness,
)


def line(y: float, x0: float = -10.0, x1: float = 10.0, m: int = 20) -> torch.Tensor:
    x = torch.linspace(x0, x1, m)
    return torch.stack([x, torch.full_like(x, y)], -1)


def reference_chamfer(a: torch.Tensor, b: torch.Tensor) -> float:
    a_to_b = sum(min(float((p - q).norm()) for q in b) for p in a) / len(a)
    b_to_a = sum(min(float((p - q).norm()) for q in a) for p in b) / len(b)
    return (a_to_b + b_to_a) / 2


def test_pairwise_chamfer_matches_the_definition():
    torch.manual_seed(0)
    lines = torch.randn(4, 6, 2) * 5
    fast = pairwise_chamfer(lines)
    for i in range(4):
        for j in range(4):
            assert abs(float(fast[i, j]) - reference_chamfer(lines[i], lines[j])) < 1e-4


def test_duplicates_are_suppressed_neighbours_and_opposite_lanes_kept():
    lines = torch.stack([
        line(0.0),                          # best
        line(0.3),                          # a copy 0.3 m off: suppressed
        line(3.5),                          # the next lane: kept
        line(0.2).flip(0),                  # the opposite direction on the same spot: kept
        line(0.0, x0=-10, x1=0),            # half of the best line: Chamfer 2.5 m away: kept
    ])
    keep = chamfer_nms(lines, torch.tensor([0.9, 0.8, 0.7, 0.6, 0.5]), max_distance_m=1.0)
    assert keep.tolist() == [True, False, True, True, True]
    # The order is the score order: the copy survives when it scores higher.
    keep = chamfer_nms(lines, torch.tensor([0.8, 0.9, 0.7, 0.6, 0.5]), max_distance_m=1.0)
    assert keep.tolist() == [False, True, True, True, True]


def test_densify_keeps_ends_and_interpolates():
    dense = densify(line(1.0, m=3)[None], 5)[0]
    assert torch.allclose(dense[:, 0], torch.tensor([-10.0, -5.0, 0.0, 5.0, 10.0]))
    assert torch.allclose(dense[:, 1], torch.ones(5))


def reference_support(grid: torch.Tensor, line: torch.Tensor, bins: int, metres: torch.Tensor) -> list[float]:
    """Point by point: bilinear density (pixel centres at (j + 0.5) / W) of the heading's bin and neighbours."""
    import math

    C, H, W = grid.shape
    values = []
    for k in range(len(line)):
        a, b = (line[0], line[1]) if k == 0 else (line[k - 1], line[k])
        step = (b - a) * metres
        heading = math.atan2(float(step[1]), float(step[0]))
        own = min(max(math.ceil((heading + math.pi) / (2 * math.pi / bins)) - 1, 0), bins - 1)
        x, y = float(line[k, 0]) * W - 0.5, float(line[k, 1]) * H - 0.5
        total = 0.0
        for channel in ((own - 1) % bins, own, (own + 1) % bins):
            for col, row in ((math.floor(x), math.floor(y)), (math.floor(x) + 1, math.floor(y)),
                             (math.floor(x), math.floor(y) + 1), (math.floor(x) + 1, math.floor(y) + 1)):
                weight = (1 - abs(x - col)) * (1 - abs(y - row))
                if 0 <= row < H and 0 <= col < W:
                    total += weight * float(grid[channel, row, col])
        values.append(total)
    return values


def test_trail_support_matches_the_reference_and_rescore_keeps_scores_in_range():
    from trailtr_pl.model.postprocess import rescore, trail_support

    torch.manual_seed(0)
    grid = torch.rand(2, 7, 12, 24) * 3
    points = torch.rand(2, 3, 5, 2) * 1.1 - 0.05  # some points just outside the tile
    metres = torch.tensor([60.0, 30.0])
    fast = trail_support(grid, points, 6, metres)
    for b in range(2):
        for q in range(3):
            assert torch.allclose(fast[b, q], torch.tensor(reference_support(grid[b], points[b, q], 6, metres)),
                                  atol=1e-4)
    scores = torch.rand(2, 3)
    rescored = rescore(scores, fast, 0.5)
    assert (rescored <= scores).all() and (rescored >= 0).all()
    assert torch.equal(rescore(scores, torch.zeros_like(fast), 0.5), torch.zeros_like(scores))


def reference_bilinear(grid: torch.Tensor, u: float, v: float, channels: list[int]) -> float:
    """Sum over ``channels`` of the bilinear density at normalised (u, v): cell centres at (j + 0.5) / W, 0 outside."""
    import math

    _, H, W = grid.shape
    x, y = u * W - 0.5, v * H - 0.5
    total = 0.0
    for col, row in ((math.floor(x), math.floor(y)), (math.floor(x) + 1, math.floor(y)),
                     (math.floor(x), math.floor(y) + 1), (math.floor(x) + 1, math.floor(y) + 1)):
        if 0 <= row < H and 0 <= col < W:
            total += (1 - abs(x - col)) * (1 - abs(y - row)) * sum(float(grid[c, row, col]) for c in channels)
    return total


def reference_snap(grid: torch.Tensor, line: torch.Tensor, bins: int, metres: torch.Tensor, search_m: float,
                   step_m: float, min_density: float, nearest_ratio: float | None = None) -> torch.Tensor:
    """One point at a time: the normal of the central difference, the density of the incoming edge's bin and
    its neighbours at every step along it, the best sample (or the nearest local maximum of at least
    ``nearest_ratio`` x the best), a parabola through it and its neighbours."""
    import math

    pts = [(float(p[0]) * float(metres[0]), float(p[1]) * float(metres[1])) for p in line]
    out = []
    half = round(search_m / step_m)
    for k, (px, py) in enumerate(pts):
        (ax, ay), (bx, by) = pts[max(k - 1, 0)], pts[min(k + 1, len(pts) - 1)]
        norm = math.hypot(bx - ax, by - ay)
        nx, ny = -(by - ay) / norm, (bx - ax) / norm
        (cx, cy), (dx, dy) = (pts[0], pts[1]) if k == 0 else (pts[k - 1], pts[k])
        heading = math.atan2(dy - cy, dx - cx)
        own = min(max(math.ceil((heading + math.pi) / (2 * math.pi / bins)) - 1, 0), bins - 1)
        channels = [(own - 1) % bins, own, (own + 1) % bins]
        profile = [reference_bilinear(grid, (px + i * step_m * nx) / float(metres[0]),
                                      (py + i * step_m * ny) / float(metres[1]), channels)
                   for i in range(-half, half + 1)]
        best = max(range(len(profile)), key=lambda i: (profile[i], -i))
        if nearest_ratio is not None:
            peaks = [i for i in range(1, len(profile) - 1) if profile[i - 1] < profile[i] >= profile[i + 1]
                     and profile[i] >= nearest_ratio * profile[best]]
            best = min(peaks, key=lambda i: (abs(i - half), i)) if peaks else best
        shift = 0.0
        if profile[best] > min_density and 0 < best < len(profile) - 1:
            left, centre, right = profile[best - 1], profile[best], profile[best + 1]
            curvature = left - 2 * centre + right
            vertex = 0.5 * (left - right) / curvature if curvature < 0 else 0.0
            shift = (best - half + max(-0.5, min(0.5, vertex))) * step_m
        out.append(((px + shift * nx) / float(metres[0]), (py + shift * ny) / float(metres[1])))
    return torch.tensor(out)


def test_snap_to_ridge_matches_the_reference():
    from trailtr_pl.model.postprocess import snap_to_ridge

    torch.manual_seed(1)
    grid = torch.nn.functional.avg_pool2d(torch.rand(2, 7, 24, 48) * 3, 3, stride=1, padding=1)
    metres = torch.tensor([24.0, 12.0])
    points = 0.2 + 0.6 * torch.rand(2, 3, 1, 2) + torch.cumsum(torch.rand(2, 3, 6, 2) * 0.05, dim=2)
    for ratio in (None, 0.3, 0.8):
        fast, _ = snap_to_ridge(grid, points, 6, metres, search_m=1.5, step_m=0.25, min_density=1.0,
                                nearest_ratio=ratio)
        for b in range(2):
            for q in range(3):
                expected = reference_snap(grid[b], points[b, q], 6, metres, 1.5, 0.25, 1.0, ratio)
                assert torch.allclose(fast[b, q], expected, atol=1e-4), (ratio, b, q)


def ridge_grid(lane_v_m: float, bins: int = 4, channel: int = 1, sigma_m: float = 0.6) -> torch.Tensor:
    """(1, bins + 1, 60, 120) grid of a 60 x 30 m tile at 0.5 m: one Gaussian ridge along u at v = lane_v_m,
    in direction channel ``channel``."""
    v = (torch.arange(60) + 0.5) * 0.5
    grid = torch.zeros(1, bins + 1, 60, 120)
    grid[0, channel] = torch.exp(-0.5 * ((v - lane_v_m) / sigma_m) ** 2)[:, None].expand(60, 120)
    return grid


def test_a_line_off_a_lane_is_moved_onto_its_ridge_and_lines_without_trail_stay():
    from trailtr_pl.model.postprocess import snap_to_ridge

    metres = torch.tensor([60.0, 30.0])
    east = torch.stack([torch.linspace(5, 55, 20), torch.full((20,), 15.0)], -1)  # heading 0: bin 1 of 4
    lines = torch.stack([east + torch.tensor([0.0, 0.9]),   # 0.9 m off the ridge at v = 15.3 m
                         east.flip(0) + torch.tensor([0.0, 0.3]),  # heading west: bin 3 (reads 2, 3, 0): no trail
                         east + torch.tensor([0.0, 4.0])])  # too far: the window's edge is the best
    grid = ridge_grid(15.3)
    snapped, on_ridge = snap_to_ridge(grid, (lines / metres)[None], 4, metres, search_m=2.0)
    snapped = snapped[0] * metres
    assert on_ridge[0].all(dim=1).tolist() == [True, False, False] and not on_ridge[0, 1:].any()
    assert (snapped[0, :, 1] - 15.3).abs().max() < 0.05  # bilinear between 0.5 m cells: a few cm off the peak
    assert torch.allclose(snapped[0, :, 0], lines[0, :, 0], atol=1e-5)  # moved along the normal only
    assert torch.allclose(snapped[1:], lines[1:], atol=1e-5)


def test_nearest_peak_keeps_a_line_on_its_lane_beside_a_busier_one():
    from trailtr_pl.model.postprocess import snap_to_ridge

    metres = torch.tensor([60.0, 30.0])
    # Two same-direction lanes 3.6 m apart, the far one twice as busy; the line runs 1.5 m off the near one.
    grid = ridge_grid(13.2) + 2 * ridge_grid(16.8)
    east = torch.stack([torch.linspace(5, 55, 20), torch.full((20,), 14.7)], -1)[None, None] / metres
    highest, _ = snap_to_ridge(grid, east, 4, metres, search_m=2.5)
    nearest, on_ridge = snap_to_ridge(grid, east, 4, metres, search_m=2.5, nearest_ratio=0.3)
    assert ((highest[0, 0] * metres)[:, 1] - 16.8).abs().max() < 0.1  # jumped to the busier lane
    assert ((nearest[0, 0] * metres)[:, 1] - 13.2).abs().max() < 0.1 and on_ridge.all()
    # A near bump below the ratio is passed over for the lane's real peak.
    faint = ridge_grid(13.2) * 0.2 + 2 * ridge_grid(16.8)
    skipped, _ = snap_to_ridge(faint, east, 4, metres, search_m=2.5, nearest_ratio=0.3)
    assert ((skipped[0, 0] * metres)[:, 1] - 16.8).abs().max() < 0.1
    with pytest.raises(ValueError, match="nearest_ratio"):
        snap_to_ridge(grid, east, 4, metres, search_m=2.5, nearest_ratio=0.0)


def reference_fill(values: list[float], known: list[bool]) -> list[float]:
    """One entry at a time: linear between the nearest known entries either side, else the nearest one."""
    idx = [i for i, k in enumerate(known) if k]
    out = []
    for i, value in enumerate(values):
        if known[i] or not idx:
            out.append(value)
            continue
        left = [j for j in idx if j < i]
        right = [j for j in idx if j > i]
        if left and right:
            a, b = left[-1], right[0]
            out.append(values[a] + (values[b] - values[a]) * (i - a) / (b - a))
        else:
            out.append(values[left[-1]] if left else values[right[0]])
    return out


def test_fill_along_line_matches_the_reference():
    from trailtr_pl.model.postprocess import fill_along_line

    torch.manual_seed(3)
    values = torch.randn(4, 5, 9, dtype=torch.float64)
    known = torch.rand(4, 5, 9) < 0.4
    known[0, 0] = False  # a row without a known entry keeps its values
    known[0, 1] = True
    known[0, 2] = torch.tensor([False] * 8 + [True])  # only the last known: repeated backwards
    filled = fill_along_line(values, known)
    for b in range(4):
        for q in range(5):
            expected = reference_fill(values[b, q].tolist(), known[b, q].tolist())
            assert filled[b, q].tolist() == pytest.approx(expected), (b, q)


def test_filling_gaps_moves_a_line_whose_end_is_out_of_reach_as_a_whole():
    from trailtr_pl.model.postprocess import snap_to_ridge

    metres = torch.tensor([60.0, 30.0])
    grid = ridge_grid(15.3)
    # 0.9 m off the ridge along most of its length, drifting to 2.9 m at the east end (out of a 2 m window).
    drift = torch.clamp(torch.linspace(-3.0, 2.0, 20), min=0.0)
    line_m = torch.stack([torch.linspace(5, 55, 20), 15.3 + 0.9 + drift], -1)
    plain, on_ridge = snap_to_ridge(grid, (line_m / metres)[None, None], 4, metres, search_m=2.0)
    filled, same = snap_to_ridge(grid, (line_m / metres)[None, None], 4, metres, search_m=2.0, fill_gaps=True)
    assert torch.equal(on_ridge, same) and on_ridge[0, 0, 0] and not on_ridge[0, 0, -1]
    plain, filled = plain[0, 0] * metres, filled[0, 0] * metres
    off = ~on_ridge[0, 0]
    assert torch.allclose(plain[off], line_m[off], atol=1e-5)  # without filling, those points stay put
    # The points out of reach move by as much as the last point that found the ridge (beyond the last
    # known point the shift is repeated), so the end no longer bends away from the lane.
    moved = (filled - line_m).norm(dim=-1)
    last_snapped = int(torch.nonzero(on_ridge[0, 0]).max())
    assert moved[last_snapped] > 0.5
    assert torch.allclose(moved[off], moved[last_snapped].expand(int(off.sum())), atol=1e-5)
    assert ((filled[~off, 1] - 15.3).abs() < 0.1).all()


def test_heading_bins_equal_the_rasterisers_yaw_bins():
    import math

    import numpy as np

    from trailtr_pl.data.raster import yaw_bins
    from trailtr_pl.model.headings import heading_bins

    for bins in (1, 2, 4, 6, 8):
        edges = [-math.pi + j * 2 * math.pi / bins for j in range(bins + 1)]
        angles = np.concatenate([np.linspace(-math.pi, math.pi, 1001), edges, [-math.pi, math.pi]])
        expected = yaw_bins(angles, bins)
        got = heading_bins(torch.tensor(angles, dtype=torch.float64), bins).numpy()
        assert (got == expected).all(), bins


def reference_unevenness(line_m: torch.Tensor) -> float:
    lengths = [float((line_m[i + 1] - line_m[i]).norm()) for i in range(len(line_m) - 1)]
    mean = sum(lengths) / len(lengths)
    spread = (sum((x - mean) ** 2 for x in lengths) / len(lengths)) ** 0.5
    return spread / mean


def test_spacing_unevenness_matches_the_definition_and_is_zero_for_even_lines():
    torch.manual_seed(0)
    lines = torch.randn(2, 3, 7, 2) * 4
    fast = spacing_unevenness(lines)
    assert fast.shape == (2, 3)
    for b in range(2):
        for q in range(3):
            assert abs(float(fast[b, q]) - reference_unevenness(lines[b, q])) < 1e-5
    assert float(spacing_unevenness(line(0.0))) < 1e-6  # evenly spaced, whatever its length
    bunched = torch.cat([line(0.0, -10, -9, 10), line(0.0, -8, 10, 10)])  # half the points in the first 2 m
    scores = rescore_spacing(torch.tensor([[0.8, 0.8]]), torch.stack([line(0.0), bunched])[None], penalty=1.0)
    assert abs(float(scores[0, 0]) - 0.8) < 1e-6 and float(scores[0, 1]) < 0.8 * 0.5


def test_tile_normalisation_keeps_each_tiles_order_and_lifts_unsure_tiles():
    scores = torch.tensor([[0.8, 0.4, 0.9], [0.2, 0.1, 0.0]])
    valid = torch.tensor([[True, True, False], [True, True, True]])  # the 0.9 is suppressed
    out = normalise_by_tile_max(scores, valid, power=0.5)
    assert torch.allclose(out[0], scores[0] / 0.8 ** 0.5) and torch.allclose(out[1], scores[1] / 0.2 ** 0.5)
    assert float(out[0, 0]) < 1.0 and abs(float(out[1, 0]) - 0.2 ** 0.5) < 1e-6
    assert torch.equal(normalise_by_tile_max(scores, None, power=0.0), scores)
    assert torch.allclose(normalise_by_tile_max(scores, None, power=1.0).amax(-1), torch.ones(2))
    empty = torch.zeros(1, 3)
    assert torch.equal(normalise_by_tile_max(empty, None, power=0.5), empty)  # no line: unchanged, no NaN
    with pytest.raises(ValueError, match="power"):
        normalise_by_tile_max(scores, None, power=1.5)
