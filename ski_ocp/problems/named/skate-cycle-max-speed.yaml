description: Steady skating at 250 W, 0.8 s strokes, the ski yaw (V half-angle) chosen in 5…35° — the highest steady glide speed v0
extends: skate-cycle-fixed
cycle:
  free_yaw: true
