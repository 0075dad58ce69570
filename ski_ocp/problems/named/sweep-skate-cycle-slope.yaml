description: skate-cycle-max-speed on tracks 0 … 5° uphill in steps of 1°
extends: skate-cycle-max-speed
sweep:
  vary:
    stroke.track_slope_deg: "0:5:1"
