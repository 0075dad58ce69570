description: Push profile F_leg(t) maximising CoM X travel over a 0.8 s stroke plus the following 0.5 s glide
model: skier
task: max-distance
stroke:
  duration: 0.8
  v0: 5.0
  laws: cosine
  track: incline
  track_slope_deg: 2.0
push:
  data: data/synthetic_force_binding.csv
snow:
  normal_force: constraint
