description: The whole jump on Bergisel, Innsbruck (HS 130) at its in-run speed of 25.8 m/s - the five-link jumper's take-off on the hill's 10.75 deg table from the in-run crouch, the flight and the landing on the curved landing area, optimised together (maximise jump distance)
model: jumper
task: jump
jumper:
  knee: true
# the hill's certificate gives the table (t = 6.5 m, alpha = 10.75 deg) and the in-run speed
# (v0 = 25.8 m/s); the landing phase is on by default on a certified hill
hill: {kind: icr2008, name: innsbruck-hs130}
# box torque bounds for now: with the torque generators (the five-link default) the whole jump
# with the landing stops at Ipopt's iteration limit (docs/MODELLING.md, "The landing")
strength:
  model: box
