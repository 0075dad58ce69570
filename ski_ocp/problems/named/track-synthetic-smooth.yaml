description: Tracking fit of the SYNTHETIC film with smooth torques (torques as states, their rates penalised instead of their size), which recovers the torques from noisy film
extends: track-synthetic
measurement:
  torque_regularisation: 0.0
  torque_rate_regularisation: 1.0e-6
