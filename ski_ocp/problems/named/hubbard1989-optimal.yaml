description: Optimal flight from Table 3's take-off (joint torques free, maximise jump distance)
model: jumper
task: optimal
takeoff:
  preset: hubbard1989
