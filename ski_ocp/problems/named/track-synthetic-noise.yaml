description: Tracking fit of the noise-free SYNTHETIC film with Gaussian noise of the stated sigmas added (seed add_noise_seed), for noise-level sweeps over measurement.sigma_angle
extends: track-synthetic
measurement:
  file: data/synthetic_film_hubbard1989_noise_free.csv
  add_noise_seed: 2000
