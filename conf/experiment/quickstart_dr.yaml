# @package _global_
# The quickstart with domain randomisation of its training tiles (issue 15, item 2): sparser tiles and
# per-trail lateral offset, wander, position jitter and yaw noise, with ranges from the trail-statistics
# report (README, "Simulated training data against the real samples"; sim = sim_organic/train, AV2 and
# CommonRoad = the shared real samples' val splits; medians, p5-p95 in brackets). The jitter and yaw
# noise were then measured on the randomised tiles themselves (`trail_stats experiment=quickstart_dr
# tiles=training`, 2026-12-23) and lowered to match AV2 (see below).
#   python -m trailtr_pl.train experiment=quickstart_dr
# Training, seed 0, 1,600 steps (README "Domain randomisation"): with the first ranges (jitter 0.45 m,
# yaw 7 deg) organic_5 37.9 AP (quickstart 42.0), AV2 18.3 (17.5), CommonRoad 15.5 (15.9), 2026-12-19.
# With these (2026-12-23, another machine): organic_5 43.0 (quickstart 44.8), AV2 24.7 (21.9),
# CommonRoad 16.0 (20.5); with these and the default keep fraction (0.3-1 uniform): 45.6, 22.4, 19.9.
defaults:
  - quickstart

data:
  # Trail amount: sim tiles are driven 2.28 (0.27-11.9) km per lane-km, AV2 0.49 (0.071-2.12), CommonRoad
  # 0.69 (0.066-11.4). A log-uniform keep fraction in [0.05, 1] has median sqrt(0.05) = 0.22, taking the
  # sim median to about 0.51 (AV2's 0.49), and reaches 0.05 x 0.27 = 0.014 at the sparse end, below the
  # real p5 (0.07); the default uniform [0.3, 1] keeps at least 30 %.
  keep_fraction: [0.05, 1.0]
  keep_fraction_scale: log
  trail_randomisation:
    # Lateral offset on road lanes: sim +0.23 m (std 0.54), AV2 -0.26 m (std 0.93), CommonRoad +0.09 m;
    # on junction connectors sim +0.18, AV2 -0.46, CommonRoad -0.35. -0.3 m moves the sim road-lane
    # median (+0.23) to the middle of the two real ones (-0.26, +0.09 -> -0.08) and the connector
    # median towards the real ones (+0.18 -> -0.12). One shift for both lane kinds: the tile does not
    # know which lane a point is on.
    lateral_offset_mean_m: -0.3
    # Spread: AV2's std 0.93 m against sim's 0.54 m needs sqrt(0.93^2 - 0.54^2) = 0.76 m more. This std
    # and the wander below (mean square 0.5^2 / 3 / 2 = 0.04 m^2) add sqrt(0.49 + 0.04) = 0.73 m.
    lateral_offset_std_m: 0.7
    wander_amplitude_m: [0.0, 0.5]
    # Not from the report (it measures no along-trail correlation): slow against the 60 m tile, so a
    # trail drifts across a tile rather than zig-zagging. A guess.
    wander_wavelength_m: [30.0, 150.0]
    # AV2's p5 is -1.93 m; beyond about 1.75 m (half a 3.5 m lane) a trail would sit in the next lane.
    max_lateral_m: 2.0
    # Heading of motion minus lane heading: sim -5.2..+5.7 deg (p5-p95), AV2 -10.5..+10.4, CommonRoad
    # -3.2..+3.0 (sim_organic uses the ground_truth sensor: no position noise). A segment of length L
    # with endpoint noise s turns by about sqrt(2) s / L, which put the first range at [0, 0.45] m.
    # Measured on 2,000 randomised training tiles (trail_stats tiles=training) that gave -13.4..+13.3
    # deg, a quarter wider than AV2; [0, 0.3] m gives -11.1..+11.1 (AV2 98 % inside the tiles' p1-p99,
    # KS 0.10), which is kept. CommonRoad's spread is four times narrower; one range cannot match both.
    position_jitter_m: [0.0, 0.3]
    # Recorded yaw minus heading of motion: sim -2.3..+2.0 deg (p5-p95), AV2 -9.3..+5.3, CommonRoad
    # -0.8..+2.0. The first range, [0, 7] deg from AV2's rms, measured -14.6..+14.8 on the randomised
    # tiles: the jitter above already turns the headings of motion the yaw is compared with. With the
    # jitter at 0.3 m, [0, 3] deg measures -10.4..+10.6 (AV2 99 % inside, KS 0.15). The trail grid takes
    # directions from the displacement, so this reaches only segments that hardly move.
    yaw_noise_deg: [0.0, 3.0]
