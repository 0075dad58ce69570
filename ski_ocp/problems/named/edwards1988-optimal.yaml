description: Optimal flight from the measured take-off of M. Edwards (M.E.), Table 2; measured 55.0 m
extends: hubbard1989-optimal
takeoff:
  preset: edwards1988
