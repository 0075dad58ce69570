description: jump-hubbard1989 without the extension - the posture held on the table (the torques keep it; the nearest crouch to the in-run crouch that can be held to the edge), the flight optimised; what the take-off's extension is worth
extends: jump-hubbard1989
inrun:
  free_crouch: true
  hold_crouch: true
joint_limits:
  # leaving crouched (theta about 120 deg), the flight takes the table's theta bound
  theta_deg: [5.0, 150.0]
