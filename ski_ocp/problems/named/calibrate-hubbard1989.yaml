description: Fit lift and drag scales so that the rigid Table 3 flight gives 91.86 m in 3.62 s
extends: hubbard1989-rigid
task: calibrate
calibration:
  target_distance: 91.86
  target_flight_time: 3.62
  parameters: [lift_scale, drag_scale]
