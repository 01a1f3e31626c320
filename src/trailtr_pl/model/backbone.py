"""ResNet backbone on the multi-channel trail grid, returning multi-scale features of width d.

TrailTR replaces MapTRv2's camera/lidar BEV encoder with one ResNet applied directly to the rasterised
trails, so the grid already *is* the bird's-eye view: no view transform, no encoder.
"""

from __future__ import annotations

import warnings

import torch
import torchvision
from torch import Tensor, nn

# Output channels of stages C2..C5 (strides 4, 8, 16, 32).
_STAGE_CHANNELS = {
    "resnet18": (64, 128, 256, 512),
    "resnet34": (64, 128, 256, 512),
    "resnet50": (256, 512, 1024, 2048),
}


class Backbone(nn.Module):
    """ResNet trunk + per-level 1x1 projection to ``d_model`` with GroupNorm.

    Args:
        name: ``resnet18``, ``resnet34`` or ``resnet50`` (torchvision, randomly initialised).
        in_channels: grid channels C (= direction bins + optional speed channel).
        d_model: width of every returned level.
        out_levels: ResNet stages to return, 2..5 (C3..C5 = strides 8, 16, 32 by default).
        weights: optional path to a local torchvision-style ResNet state dict. Keys whose shape does not
            fit (the first conv when C != 3, the ImageNet fc) are dropped; missing keys are warned about.
        norm_groups: GroupNorm groups of the projections.
    """

    def __init__(
        self,
        *,
        name: str = "resnet50",
        in_channels: int,
        d_model: int = 256,
        out_levels: tuple[int, ...] | list[int] = (3, 4, 5),
        weights: str | None = None,
        norm_groups: int = 32,
    ) -> None:
        super().__init__()
        if name not in _STAGE_CHANNELS:
            raise ValueError(f"unknown backbone {name!r}; choose from {sorted(_STAGE_CHANNELS)}")
        self.out_levels = tuple(int(level) for level in out_levels)
        if not self.out_levels or any(level not in (2, 3, 4, 5) for level in self.out_levels):
            raise ValueError(f"out_levels must be a non-empty subset of 2..5, got {self.out_levels}")
        net = getattr(torchvision.models, name)(weights=None)
        # The stem sees C trail channels instead of RGB; same geometry as the original conv.
        net.conv1 = nn.Conv2d(in_channels, 64, kernel_size=7, stride=2, padding=3, bias=False)
        if weights is not None:
            _load_local_weights(net, weights)
        self.stem = nn.Sequential(net.conv1, net.bn1, net.relu, net.maxpool)
        # Stages above the deepest requested level are dropped (no dead parameters under DDP).
        self.stages = nn.ModuleList(
            [net.layer1, net.layer2, net.layer3, net.layer4][: max(self.out_levels) - 1]
        )
        channels = self._channels = _STAGE_CHANNELS[name]
        self.proj = nn.ModuleList(
            [
                nn.Sequential(
                    nn.Conv2d(channels[level - 2], d_model, kernel_size=1), nn.GroupNorm(norm_groups, d_model)
                )
                for level in self.out_levels
            ]
        )

    @property
    def strides(self) -> tuple[int, ...]:
        """Input pixels per cell of each returned level (2^level): cell i is centred on input pixel stride * i."""
        return tuple(2**level for level in self.out_levels)

    @property
    def stage_strides(self) -> tuple[int, ...]:
        """Strides of the raw stages C2.. that ``forward_stages`` returns."""
        return tuple(2 ** (level + 2) for level in range(len(self.stages)))

    @property
    def stage_channels(self) -> tuple[int, ...]:
        """Channels of the raw stages C2.. that ``forward_stages`` returns."""
        return self._channels[: len(self.stages)]

    def forward_stages(self, grid: Tensor) -> tuple[list[Tensor], dict[int, Tensor]]:
        """(the ``forward`` levels, the raw stage outputs by level: {2: (B, C_2, H/4, W/4), ...})."""
        x = self.stem(grid)
        stages = {}
        for level, stage in enumerate(self.stages, start=2):
            x = stage(x)
            stages[level] = x
        levels = [proj(stages[level]) for proj, level in zip(self.proj, self.out_levels, strict=True)]
        return levels, stages

    def forward(self, grid: Tensor) -> list[Tensor]:
        """grid (B, C, H, W) -> one (B, d, H_l, W_l) map per ``out_levels`` entry, H_l = ceil(H / 2^l)."""
        return self.forward_stages(grid)[0]


def _load_local_weights(net: nn.Module, path: str) -> None:
    state = torch.load(path, map_location="cpu", weights_only=True)
    own = net.state_dict()
    fitting = {k: v for k, v in state.items() if k in own and own[k].shape == v.shape}
    skipped = sorted(set(state) - set(fitting))
    missing, _ = net.load_state_dict(fitting, strict=False)
    if missing or skipped:
        warnings.warn(
            f"backbone weights {path}: {len(missing)} missing keys {missing[:5]}, "
            f"{len(skipped)} unused/mismatched keys {skipped[:5]}",
            stacklevel=3,
        )
