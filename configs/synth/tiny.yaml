# `dul synth --preset tiny`: a few seconds on 2 cores; the test suites' world.
train_places: 4
test_places: 3
distractor_places: 2
scenes: 6            # SUES-200 layout
drone_size: 64
satellite_size: 64
altitudes_m: [110, 85]
pitches_deg: [55, 45]
azimuth_steps: 3
supersample: 1
satellite_extent_m: 90
scene:
  extent_m: 120
  cell_m: 0.5
cloud_spacing_m: 0.5
