"""Transcription and Ipopt options from a problem's ``transcription`` and ``solver`` sections,
and a phase's numerics from its entry of a ``phases`` section.

The engine reads these sections by attribute (``method``, ``degree``, ``controls``;
``max_iter``, ``tol``, ``linear_solver``, ``print_level``, ``options``), so any object with
those attributes works; it does not import the problem schema.
"""

from __future__ import annotations

from ski_ocp.ocp.collocation import LGR, HermiteSimpson, Transcription, Trapezoidal


def transcription_of(spec) -> Transcription:
    """The transcription a ``transcription:`` section names (LGR of a degree, Hermite–Simpson
    or trapezoidal; controls constant or linear on each interval)."""
    if spec.method == "lgr":
        return LGR(spec.degree, controls=spec.controls)
    if spec.method == "hermite-simpson":
        return HermiteSimpson(controls=spec.controls)
    return Trapezoidal(controls=spec.controls)


def ipopt_options(spec, **defaults) -> dict:
    """Ipopt options of a ``solver:`` section: its fields, then the caller's ``defaults`` (a
    problem family's measured choices), then the section's own ``options`` on top."""
    opts = {"max_iter": spec.max_iter, "tol": spec.tol, "linear_solver": spec.linear_solver,
            "print_level": spec.print_level}
    opts.update(defaults)
    opts.update(spec.options)
    return opts


def phase_options(ocp, spec) -> dict:
    """A phase's numerics from its entry of a ``phases:`` section (``problems/phases.py``):
    sets the duration of the phase's statement ``ocp`` (fixed where the bounds are equal, else
    free within them from ``duration_guess``) and returns the ``transcription`` and
    ``intervals`` for ``MultiPhaseOCP.add_phase(name, ocp, **phase_options(ocp, spec))``."""
    lo, hi = spec.duration
    if lo == hi:
        ocp.fixed_time(lo)
    else:
        ocp.free_time(lo, hi, init=spec.duration_guess)
    return {"transcription": transcription_of(spec), "intervals": spec.intervals}
