description: jump-hubbard1989 over in-run speeds v_in = 22 ... 25 m/s in steps of 0.5, each whole jump continued from its neighbour's
extends: jump-hubbard1989
sweep:
  vary:
    inrun.speed: "22:25:0.5"
