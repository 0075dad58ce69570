description: The whole jump on Planica (HS 138) at an in-run speed of 25.8 m/s (its certificate gives none; Innsbruck's) - the take-off on the hill's 11 deg table, the flight and the landing, optimised together (maximise jump distance)
model: jumper
task: jump
jumper:
  knee: true
hill: {kind: icr2008, name: planica-hs138}
inrun:
  speed: 25.8
# box torque bounds for now: with the torque generators (the five-link default) the whole jump
# with the landing stops at Ipopt's iteration limit (docs/MODELLING.md, "The landing")
strength:
  model: box
