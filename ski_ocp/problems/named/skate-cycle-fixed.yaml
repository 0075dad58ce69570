description: Steady skating at 250 W, 0.8 s strokes on skis yawed 15° (flat track) — the push profile that holds the highest glide speed v0, stroke after stroke
model: skier
task: cycle-max-speed
stroke:
  duration: 0.8
  laws: cosine
  track: incline
  track_slope_deg: 0.0
  ski_yaw_deg: 15.0
cycle:
  power_w: 250.0
  free_yaw: false
transcription:
  intervals: 20
