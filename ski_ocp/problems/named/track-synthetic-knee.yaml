description: Tracking fit of the five-link jumper (knees) to the shipped SYNTHETIC film, lift, drag and pitching-moment scales free (truth 1.32, 0.8075, 1), smooth torques (torques as states, their rates penalised)
model: jumper
task: track
jumper:
  knee: true
takeoff:
  vx: 23.7
  vy: 0.0
  angles_deg: [30, 45, 55, 30, 225]
measurement:
  file: data/synthetic_film_knee.csv
  sigma_angle: 0.01
  sigma_position: 0.02
  estimate: [lift_scale, drag_scale, pm_scale]
