description: hubbard1989-optimal with a 2 m/s head- or tailwind confined to the first, middle or last third of the flight's x range (0-90 m), calm elsewhere; six cases and calm
extends: hubbard1989-optimal
# The calm optimum flies from x = 0 to x = 89.9 m (ankle at touchdown): thirds at x = 30 and
# 60 m. Stations (numbered from 0): 0 at x = 0 and 1 at 29 carry the first third's wind
# (constant before x = 0), 2 at 30 is calm, 3 at 31 and 4 at 59 the middle third's, 5 at 60
# calm, 6 at 61 the last third's (constant after it, to the landing). The ramps between a
# third's wind and calm are 1 m long and lie inside that third.
wind:
  stations:
    - {x: 0.0, wx: 0.0, wy: 0.0}
    - {x: 29.0, wx: 0.0, wy: 0.0}
    - {x: 30.0, wx: 0.0, wy: 0.0}
    - {x: 31.0, wx: 0.0, wy: 0.0}
    - {x: 59.0, wx: 0.0, wy: 0.0}
    - {x: 60.0, wx: 0.0, wy: 0.0}
    - {x: 61.0, wx: 0.0, wy: 0.0}
sweep:
  together: true
  vary:
    # calm, headwind in the first / middle / last third, tailwind in the first / middle / last
    wind.stations.0.wx: [0, -2, 0, 0, 2, 0, 0]
    wind.stations.1.wx: [0, -2, 0, 0, 2, 0, 0]
    wind.stations.3.wx: [0, 0, -2, 0, 0, 2, 0]
    wind.stations.4.wx: [0, 0, -2, 0, 0, 2, 0]
    wind.stations.6.wx: [0, 0, 0, -2, 0, 0, 2]
