description: skate-cycle-v2 at mean powers 150 … 450 W in steps of 50 W — the speed-power curve with poles
extends: skate-cycle-v2
sweep:
  vary:
    cycle.power_w: "150:450:50"
