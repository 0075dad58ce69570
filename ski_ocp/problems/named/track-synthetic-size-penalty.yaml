description: Tracking fit of the SYNTHETIC film with the first version's objective, the torques as controls with a penalty on their size (1e-6 ∫T² dt) instead of their rates, whose torques follow the noise (for comparison with track-synthetic)
extends: track-synthetic
measurement:
  torque_regularisation: 1.0e-6
  torque_rate_regularisation: 0.0
