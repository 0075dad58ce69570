"""The solution of a multi-phase problem: the whole problem's status and objective, each phase
as an ordinary ``Solution`` on its local time, the whole horizon sampled by absolute time; the
same result contract as a single-phase solution (``ocp/trajectory.py``: ``names``,
``sample``, ``final_time``, ``phases``, status; unknown names raise ``KeyError``, times outside
the horizon ``ValueError``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ski_ocp.errors import InputError
from ski_ocp.ocp.accuracy import IntervalDefects, interval_defects
from ski_ocp.ocp.solution import PhaseInfo, Solution, SolveOutcome, bound_active, horizon_times

__all__ = ["MultiPhaseSolution"]


@dataclass(kw_only=True)
class MultiPhaseSolution(SolveOutcome):
    """A multi-phase solution: status and objective of the whole problem, each phase as an
    ordinary ``Solution`` on its local time (``phase(name)``), and the whole horizon by
    absolute time (``sample``)."""

    phases: list
    _solutions: dict = None
    _w: np.ndarray = None

    @classmethod
    def from_nlp(cls, nlp, res, stats, cval, build_s, solve_s):
        w = np.array(res["x"]).ravel()
        g = np.array(res["g"]).ravel()
        lam_x, lam_g = np.array(res["lam_x"]).ravel(), np.array(res["lam_g"]).ravel()
        sols, infos, start = {}, [], 0.0
        for name, pn in nlp.phase_nlps.items():
            ix, rows = nlp.idx[name], nlp.row_slices[name]
            part = {"x": w[ix], "g": g[rows], "lam_x": lam_x[ix], "lam_g": lam_g[rows]}
            sol = Solution.from_nlp(pn, part, stats, cval[nlp.cidx[name]], build_s, solve_s)
            sols[name] = sol
            lo, hi, _ = pn.ocp.final_time_bounds
            free = pn.ocp.time_is_free
            infos.append(PhaseInfo(name, start, sol.final_time, (lo, hi), free,
                                   bound_active(sol.final_time, lo, hi, free)))
            start += sol.final_time
        link = slice(nlp.n_phase_rows, nlp.ng)
        viol = np.maximum(np.maximum(nlp.lbg[link] - g[link], g[link] - nlp.ubg[link]), 0.0)
        violation = max([s.constraint_violation for s in sols.values()]
                        + [float(np.max(viol * nlp.g_scale[link], initial=0.0))])
        if not np.isfinite(g).all():
            violation = float("inf")
        terms = np.array(nlp.terms_fun(w, cval)).ravel()
        params = {}
        for name, sl in nlp.parameter_slices.items():
            val = w[sl] * nlp.w_scale[sl]
            params[name] = float(val[0]) if val.size == 1 else val
        first = next(iter(sols.values()))
        messages = list(nlp.messages)
        return cls(phases=infos, status=first.status, success=first.success,
                   iterations=first.iterations,
                   objective=float(np.sum(terms)) if terms.size else 0.0,
                   objective_terms=dict(zip(nlp.term_names, map(float, terms))),
                   constraint_violation=violation, parameters=params,
                   timings=dict(first.timings), messages=messages, _solutions=sols, _nlp=nlp,
                   _w=w, _lam_x=lam_x, _lam_g=lam_g, _constants=cval)

    # ---- phases ----------------------------------------------------------------------------
    @property
    def phase_names(self) -> list[str]:
        return [p.name for p in self.phases]

    def phase(self, name: str) -> Solution:
        """Phase ``name`` as an ordinary ``Solution`` (local time 0 .. its duration)."""
        if name not in self._solutions:
            raise InputError(f"no phase named '{name}' (phases: {', '.join(self._solutions)})",
                             field="phase")
        return self._solutions[name]

    def phase_info(self, name: str) -> PhaseInfo:
        self.phase(name)
        return next(p for p in self.phases if p.name == name)

    @property
    def final_time(self) -> float:
        """The end of the whole horizon [s] (the sum of the durations)."""
        return self.phases[-1].end

    def interval_defects(self, rtol: float = 1e-10, atol: float = 1e-12) -> dict:
        """{phase: IntervalDefects}: every interval of every phase re-integrated from the
        solution's state at its start with its own controls (``accuracy.interval_defects``;
        ``rtol``, ``atol``: the integrator's tolerances)."""
        out: dict[str, IntervalDefects] = {}
        for name in self.phase_names:
            out[name] = interval_defects(self._solutions[name], rtol, atol)
        return out

    @property
    def names(self) -> list[str]:
        """The names :meth:`sample` knows: every phase's states, controls, algebraics and the
        parameters, each once, in phase order."""
        return list(dict.fromkeys(n for s in self._solutions.values() for n in s.names))

    def sample(self, name: str, t, phase: str | None = None) -> np.ndarray:
        """Value of a state, control, algebraic or parameter at absolute times ``t`` [s]
        (phase k's local time is t minus its start), by each phase's own interpolants.

        Where phases meet, a time belongs to the phase that starts there (the value after a
        jump), unless only the phase that ends there has the variable.

        Parameters
        ----------
        name : str
            A variable of :attr:`names`.
        t : float or array_like
            Times [s] in the horizon [0, ``final_time``].
        phase : str, optional
            Sample that phase only (times within it), where a name lives in several phases or
            to be explicit.

        Returns
        -------
        numpy.ndarray
            ``(len(t),)`` for a scalar variable, ``(len(t), size)`` otherwise.

        Raises
        ------
        KeyError
            For an unknown name, whatever the times (the message lists the known ones), or a
            name the given ``phase`` lacks.
        ValueError
            For a time outside the horizon (or outside ``phase``) or not finite, or in a phase
            that lacks the variable. (An unknown ``phase``: ``InputError``, a ValueError.)
        """
        holders = [p.name for p in self.phases if name in self._solutions[p.name].names]
        if not holders and name not in self.parameters:
            raise KeyError(f"no variable {name!r}; known: {', '.join(self.names)}")
        t = horizon_times(t, self.final_time)
        if name in self.parameters:
            return np.full(t.shape, self.parameters[name]) if np.ndim(self.parameters[name]) \
                == 0 else np.tile(self.parameters[name], (t.size, 1))
        tol = 1e-9 * (1.0 + abs(self.final_time))
        if phase is not None:
            info = self.phase_info(phase)
            if phase not in holders:
                raise KeyError(f"{name!r} is not a variable of phase '{phase}' (it is in "
                               f"{', '.join(holders)})")
            if np.any(t < info.start - tol) or np.any(t > info.end + tol):
                raise ValueError(f"times outside phase '{phase}' [{info.start:g}, "
                                 f"{info.end:g}] s")
            return self._solutions[phase].sample(name, np.clip(t - info.start, 0.0,
                                                               info.duration))
        starts = np.array([p.start for p in self.phases])
        k = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.phases) - 1)
        for i in range(t.size):
            ph = self.phases[k[i]]
            if ph.name not in holders and k[i] > 0 and abs(t[i] - ph.start) <= tol \
                    and self.phases[k[i] - 1].name in holders:
                k[i] -= 1
        out = None
        for kk in np.unique(k):
            ph = self.phases[kk]
            if ph.name not in holders:
                raise ValueError(f"{name!r} is not a variable of phase '{ph.name}' "
                                 f"[{ph.start:g}, {ph.end:g}] s (it is in "
                                 f"{', '.join(holders)}); sample within those phases or give "
                                 "phase=")
            m = k == kk
            vals = self._solutions[ph.name].sample(name, np.clip(t[m] - ph.start, 0.0,
                                                                 ph.duration))
            if out is None:
                out = np.zeros((t.size,) + vals.shape[1:])
            if vals.shape[1:] != out.shape[1:]:
                raise ValueError(f"{name!r} has another size in another phase; give phase=")
            out[m] = vals
        return out

    # ---- what warm starts, continuation and sensitivities read (and SolveOutcome's) ---------
    @property
    def scaled_unknowns(self) -> np.ndarray:
        return self._w

    @property
    def blocks(self) -> dict:
        """The unknowns by block, each {phase: block} (see ``Solution.blocks``)."""
        return {k: {name: s.blocks[k] for name, s in self._solutions.items()}
                for k in ("tf", "p", "x0", "Xc", "Z", "U")}

    # ---- files -----------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """JSON-serialisable: the whole problem's status and objective, and a ``phases`` list
        (each phase's start, duration, bounds and its trajectories, ``t`` absolute)."""
        def clean(x):
            x = float(x)
            return x if np.isfinite(x) else None
        phases = []
        for info in self.phases:
            d = self._solutions[info.name].to_dict()
            for k in ("status", "success", "iterations", "timings", "messages",
                      "constraint_violation", "objective"):
                d.pop(k, None)
            d["t"] = [None if v is None else v + info.start for v in d["t"]]
            phases.append({**info.to_dict(), **d})
        return {"status": self.status, "success": self.success, "iterations": self.iterations,
                "objective": clean(self.objective),
                "objective_terms": {k: clean(v) for k, v in self.objective_terms.items()},
                "constraint_violation": clean(self.constraint_violation),
                "final_time": clean(self.final_time),
                "parameters": {k: (clean(v) if np.ndim(v) == 0 else [clean(x) for x in v])
                               for k, v in self.parameters.items()},
                "timings": {k: float(v) for k, v in self.timings.items()},
                "messages": list(self.messages), "phases": phases}

    def trajectory_rows(self, names=None) -> list[dict]:
        """Rows for ``trajectory.csv`` (``results.tables.rows_text(rows, list(rows[0]))``):
        ``phase``, absolute ``t`` [s] and every state, control and algebraic (or ``names``) at
        each phase's state points; a variable a phase lacks is None (an empty cell);
        components of vector variables are columns ``name[i]``. Where phases meet, both
        phases' rows are kept (a jump shows as two rows at one time)."""
        if names is None:
            names = []
            for s in self._solutions.values():
                for group in (s.states, s.controls, s.algebraics):
                    names += [n for n in group if n not in names]
        rows = []
        for info in self.phases:
            s = self._solutions[info.name]
            values = {**s.states, **s.controls, **s.algebraics}
            cols = {}
            for n in names:
                v = values.get(n)
                if v is None:
                    cols[n] = None
                elif np.ndim(v) == 1:
                    cols[n] = v
                else:
                    cols.update({f"{n}[{i}]": v[:, i] for i in range(v.shape[1])})
            for i, t in enumerate(s.t):
                row = {"phase": info.name, "t": float(t + info.start)}
                row.update({n: (None if v is None else float(v[i])) for n, v in cols.items()})
                rows.append(row)
        keys = list(dict.fromkeys(k for r in rows for k in r))
        return [{k: r.get(k) for k in keys} for r in rows]
