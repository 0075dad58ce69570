"""Measured flights of the jumper (Hubbard et al. 1989 model, docs/MEASURED_FLIGHTS.md): film CSV
and smoothing, the synthetic film, inverse dynamics, the tracking OCP, the ``inverse-dynamics``
and ``track`` tasks and their figures."""
