description: The hill's safety on Innsbruck (HS 130) - jump-innsbruck over in-run speeds v0 - 1.5 ... v0 + 1.5 m/s (v0 = 25.8) by 0.5 and uniform winds -2, 0, +2 m/s, each the optimal whole jump with the landing, continued from its neighbour's; the landing distance against the equivalent fall height and the peak landing force
extends: jump-innsbruck
sweep:
  vary:
    inrun.speed: [24.3, 24.8, 25.3, 25.8, 26.3, 26.8, 27.3]
    wind.x: [-2.0, 0.0, 2.0]
