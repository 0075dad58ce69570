description: Rigid flight from seed Table 3 (rigid-maintenance torques), seed Fig. 6 (91.86 m, 3.62 s)
model: jumper
task: simulate
takeoff:
  preset: hubbard1989
