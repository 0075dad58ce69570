description: jump-hubbard1989 with box torque bounds instead of the torque generators (knee +-600 N m at any speed, docs/MODELLING.md) - the whole jump of a jumper stronger than any human, for comparison with the generators' take-off
extends: jump-hubbard1989
strength:
  model: box
