"""Direction bins in torch, for the model side: the same bins the rasteriser counts trails into.

Bin j of n holds headings in (-pi + j 2pi/n, -pi + (j + 1) 2pi/n]; -pi is the same direction as pi and
falls in the last bin. ``data.raster.yaw_bins`` is the numpy twin, and a test keeps the two equal.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor


def heading_bins(heading: Tensor, bins: int) -> Tensor:
    """(...) heading in radians, [-pi, pi] -> (...) long direction bin in [0, bins)."""
    heading = torch.where(heading <= -math.pi, torch.full_like(heading, math.pi), heading)
    return torch.ceil((heading + math.pi) / (2 * math.pi / bins)).long().sub(1).clamp(0, bins - 1)


def point_headings(lines_m: Tensor) -> Tensor:
    """(..., m, 2) metres -> (..., m) heading of the edge arriving at each point (the first point takes its
    outgoing edge's heading)."""
    step = torch.diff(lines_m, dim=-2)
    step = torch.cat([step[..., :1, :], step], dim=-2)
    return torch.atan2(step[..., 1], step[..., 0])
