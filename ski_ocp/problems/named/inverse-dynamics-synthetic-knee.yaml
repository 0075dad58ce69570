description: Joint torques (knees too) and aerodynamic loads from the shipped SYNTHETIC film of the five-link jumper (truth lift x1.1, drag x0.95 of the default scales)
model: jumper
task: inverse-dynamics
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
