description: The whole jump at an in-run speed of 23.5 m/s - the five-link jumper's take-off on the 10 deg table from the in-run crouch, then the flight, optimised together (maximise jump distance)
model: jumper
task: jump
jumper:
  knee: true
inrun:
  speed: 23.5
guess:
  # the table phase alone then the flight from its edge, and the optimum of a coarser mesh:
  # the whole jump has several local optima (docs/MODELLING.md)
  multistart: 2
solver:
  # with the torque generators the first start takes about 900 Ipopt iterations (the box:
  # 73), the headwind's more than 1000
  max_iter: 3000
