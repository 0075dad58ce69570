description: >-
  The strength scale (every torque generator's T0 multiplied) with which the lab squat jump
  (task squat-jump: ski boots, feet on level ground, from the in-run crouch, no
  countermovement, at most 0.5 s) reaches 0.30 m. For comparison, not results: imitation
  jumps of national ski jumpers reach about 0.28 m in ski-jumping boots and 0.43-0.46 m in
  sports shoes; the squat-jump peak power of trained men is about 50-60 W per kg. Then the
  calibrated athlete's whole jump (jump-hubbard1989 at that scale).
model: jumper
task: calibrate-strength
jumper:
  knee: true
strength:
  model: generators
  calibrate_to_jump_height_m: 0.30
transcription:
  intervals: 30
