"""Batch sweeps of a problem over one or more fields (``ski-ocp sweep``).

A sweep varies fields of a problem (``--vary takeoff.vx=22:26:0.5``, or the problem file's
``sweep: vary:`` block): a range ``start:stop:step`` (inclusive, float-safe) or a comma list;
several varied fields make a grid. Every point is the problem with those values set, validated
before anything is solved (a bad point is bad input: exit 2, nothing solved).

Continuation. The points are put in a line in which each point neighbours the previous one
(the grid is walked as a snake), the line is cut into as many contiguous *chains* as there are
workers, and each chain is solved in order on one worker, every point warm-started from its
converged neighbour (primal values and multipliers: the jumper's take-off enters the NLP as
constants, so one NLP serves the whole chain). A point that fails is retried cold (the rigid
flight guess), then from its other neighbour once that one has converged; only then it is
marked failed, with its reason. A failure never stops the sweep.

Skier push problems (``task: max-distance`` / ``min-effort``) continue the same way: the
initial glide speed, mu, the drag area, the work budget and the glide time are constants of
the push NLP (``skier.push.constants_for``), so a chain varying only those re-solves one built
NLP from its neighbour's optimum; varying anything else (the ski yaw, the mesh) rebuilds the
NLP for the point and still starts from the neighbour's trajectory. A cold start is
``skier.push.solve_push`` from the point's own no-push stroke (via the coarse mesh, as
``ski-ocp solve`` does, without the Baumgarte comparison solve). The records and
``summary.csv`` carry the stroke's numbers (``SKIER_POINT_FIELDS``). Other problems (the
skier replay, jumper simulations) run each point cold through ``ski_ocp.app.run.run``.

Execution. ``workers=1``: in this process. ``workers=N``: a process pool (``spawn`` context:
Ipopt is not thread-safe, and forked CasADi state is not to be trusted). ``scheduler=ADDRESS``:
the same chains on a Dask distributed cluster (dask is optional, imported only then; the
workers must be able to import ``ski_ocp`` and, to resume, share the output folder).

Resumability. Every finished point is written as it completes, atomically: first its
trajectory ``points/<key>.csv``, then ``points/<key>.json`` (the JSON is the mark of a finished
point; a point without it is recomputed, never half-read). The JSON carries a hash of the
point's fully resolved problem, so ``--resume`` skips only points solved for the same problem.
``summary.csv`` is rebuilt from the point files, one row per point of the sweep.

Sensitivity (jumper ``task: optimal``): d(distance)/d(vx) and d(distance)/d(vy) at the nominal
take-off (the problem's own), by finite differences over the sweep and by central differences
of re-solves, and from the NLP's parametric sensitivity — see :func:`parametric_sensitivity`.
"""
