# `dul synth --preset demo`: the demo's world (about a minute on 2 cores). 120 training places:
# with 40 the model had 40 prompt/satellite pairs to learn the prompt path from and memorised
# them (train accuracy 1.0 by step 100; test R@1 22.22 / 8.33 against 38.19 / 66.67 with 120,
# measured with the shipped train config).
train_places: 120
# SUES-200's split: 120 training and 80 test places. With 24 test places (until 2026-12-18) one
# place was 4.17 points of R@1 and those 24 favoured the prompt's own pixels (its mean-centred
# 8 px row 95.83 there, 70.00 on these 80); docs/demo-findings.md, "80 test places".
test_places: 80
# 40 distractor satellites: between University-1652's 250 for 701 test places and SUES-200's
# gallery, which keeps the 120 training satellites beside the 80 test ones.
distractor_places: 40
scenes: 40           # SUES-200 layout
drone_size: 96
satellite_size: 96
altitudes_m: [110, 90, 70]
pitches_deg: [58, 50, 42]
azimuth_steps: 4
supersample: 2
# What the benchmarks do not give stage 1 (docs/stage1.md, "The reconstruction's frame"): each
# place's orbit starts at a heading of its own, and flies its altitudes times a factor of its own
# (log-normal, sigma 0.1: an altitude guess within +-20% for 95% of the places).
random_heading: true
altitude_jitter: 0.1
# A flight log per view (<image>.json, the recorded yaw off by a 5 degree compass error) for the
# demo's third condition; only render.heading_from_flight_log reads it.
flight_log_compass_error_deg: 5
satellite_extent_m: 100
scene:
  extent_m: 150
  cell_m: 0.3
write_cloud: false
appearance:
  season: 0.3
  blur_px: 0.6
  noise: 2.0
satellite_light:
  azimuth_deg: 160
  elevation_deg: 58
