description: hubbard1989-optimal over take-off vx = 22 … 26 m/s in steps of 0.5
extends: hubbard1989-optimal
sweep:
  vary:
    takeoff.vx: "22:26:0.5"
