# Path tracking: a 2-3 joint chain hanging from its base (gravity along +x) that reaches a point
# off the sheet's plane, holds 1 g there, and tracks a 3 mm tip circle at 0.5 Hz with its own
# (model-based) controller. The objectives: the RMS tip error over the circle and the laminate's area.
name: track_circle
family: chain
joints: [2, 3]
sheet_mm: [200, 120]
stack: thesis
gravity_direction: [1, 0, 0]
payload_g: 1
targets:
  points_mm: [[130, 15, 30]]
  tolerance_mm: 1.0
  path: {circle: {radius_mm: 3, freq_hz: 0.5}}
objectives: [tracking_mm, area_mm2]
