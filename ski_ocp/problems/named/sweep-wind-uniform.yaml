description: hubbard1989-optimal in a uniform horizontal wind, 3 m/s headwind to 3 m/s tailwind in steps of 0.5, against the FIS wind compensation
extends: hubbard1989-optimal
sweep:
  vary:
    wind.x: "-3:3:0.5"
