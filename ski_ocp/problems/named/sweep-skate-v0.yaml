description: skate-push-max-distance over the initial glide speed v0 = 4.0 … 6.0 m/s in steps of 0.5
extends: skate-push-max-distance
sweep:
  vary:
    stroke.v0: "4.0:6.0:0.5"
