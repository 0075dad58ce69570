description: Optimal flight from the measured take-off of P. Ulaga (P.U.), Table 2; measured 72.0 m (second round)
extends: hubbard1989-optimal
takeoff:
  preset: ulaga1988
