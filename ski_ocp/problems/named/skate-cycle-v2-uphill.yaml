description: skate-cycle-v2 on a 3° uphill track (V2 / G3 uphill, where the poles give much of the propulsion)
extends: skate-cycle-v2
stroke:
  track_slope_deg: 3.0
