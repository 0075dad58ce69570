description: V2 skating (a double-pole push with every leg stroke) at 250 W, 0.8 s strokes on the flat, the ski yaw chosen in 5…35° and the poling time free — the highest steady glide speed v0
extends: skate-cycle-max-speed
poles:
  length: 1.55
  reach: 0.65
  plant_angle_deg: 75.0
  max_force_body_weights: 0.6
  max_work_share: 0.5
  min_duration: 0.1
  intervals: 6
