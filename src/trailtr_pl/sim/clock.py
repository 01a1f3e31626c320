"""Time labels of a recording that are not exact multiples of the simulation step.

A simulated recording samples every vehicle at exact steps (0.1, 0.2 or 0.5 s), so every gap between
two samples of one trail is one of a few exact values. Real logs are not: Argoverse 2's sensor logs
stamp each lidar sweep with the time it was taken, and their gaps alternate between 0.0995 and 0.1002 s
(below every exactly stepped simulated gap, in the README's trail-statistics table). ``jitter_sample_times``
moves each sampling instant of a recording by its own offset, uniform in ``[-jitter_s, +jitter_s]``,
and every row sampled at that instant by the same offset, as one sweep's rows share one stamp. Positions
stay where they were: the label moves, not the vehicle. Nothing here knows about SUMO or configs.
"""

from __future__ import annotations

import numpy as np
import pandas as pd


def jitter_sample_times(trails: pd.DataFrame, jitter_s: float, rng: np.random.Generator) -> pd.DataFrame:
    """``trails`` with column ``t`` moved per sampling instant by a uniform offset in ``[-jitter_s, jitter_s]``.

    Rows with the same ``t`` to the microsecond (one instant of the recording) get the same offset, so trails sampled
    together stay together. ``jitter_s`` must be below half the smallest gap between two distinct
    instants, so the order of every trail's samples is kept (checked; a ValueError names both numbers).
    Draws one uniform number per distinct instant, in increasing time order; nothing when ``jitter_s``
    is 0 (the frame is returned unchanged).
    """
    if not jitter_s >= 0:
        raise ValueError(f"clock jitter_s must be >= 0, got {jitter_s}")
    if jitter_s == 0 or trails.empty:
        return trails
    t = trails["t"].to_numpy(np.float64)
    # One instant to the microsecond: times computed from a step (ghost tracks) may differ in the last bits.
    instants, which = np.unique(np.round(t, 6), return_inverse=True)
    if len(instants) > 1:
        closest = float(np.diff(instants).min())
        if 2 * jitter_s >= closest:
            raise ValueError(f"clock jitter_s {jitter_s} s must be below half the smallest gap between two "
                             f"sampling instants ({closest:g} s): samples would change order")
    offsets = rng.uniform(-jitter_s, jitter_s, len(instants))
    return trails.assign(t=(t + offsets[which]).astype(trails["t"].dtype))
