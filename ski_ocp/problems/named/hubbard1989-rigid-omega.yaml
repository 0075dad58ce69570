description: Rigid flight from Table 3 with the take-off angular velocity chosen to maximise distance
extends: hubbard1989-rigid
task: rigid-omega
free_parameters:
  omega: {lb: -2.0, ub: 1.0, init: -0.34}
