description: Tracking fit of the jumper model to the shipped SYNTHETIC film data, lift, drag and pitching-moment scales free (truth 1.32, 0.8075, 1), smooth torques (torques as states, their rates penalised)
model: jumper
task: track
takeoff:
  preset: hubbard1989
measurement:
  file: data/synthetic_film_hubbard1989.csv
  sigma_angle: 0.01
  sigma_position: 0.02
  estimate: [lift_scale, drag_scale, pm_scale]
