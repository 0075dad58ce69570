description: Joint torques and aerodynamic loads from the shipped SYNTHETIC film data (truth lift x1.1, drag x0.95 of the default scales)
model: jumper
task: inverse-dynamics
takeoff:
  preset: hubbard1989
measurement:
  file: data/synthetic_film_hubbard1989.csv
  sigma_angle: 0.01
  sigma_position: 0.02
