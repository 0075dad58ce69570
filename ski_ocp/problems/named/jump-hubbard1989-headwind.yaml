description: jump-hubbard1989 in a uniform 2 m/s headwind (one field of sweep-wind-uniform), the take-off re-optimised too, for the FIS wind compensation
extends: jump-hubbard1989
wind:
  x: -2.0
