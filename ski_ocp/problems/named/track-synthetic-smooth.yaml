description: The same fit as track-synthetic (smooth torques, the default objective since the rate penalty replaced the size penalty), under the name it had when it was the option
extends: track-synthetic
measurement:
  torque_regularisation: 0.0
  torque_rate_regularisation: 1.0e-6
