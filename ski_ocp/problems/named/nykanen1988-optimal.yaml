description: Optimal flight from the measured take-off of M. Nykanen (M.N.), Table 2; measured 89.5 m
extends: hubbard1989-optimal
takeoff:
  preset: nykanen1988
