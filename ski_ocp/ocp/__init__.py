"""Direct-collocation optimal control: statement, transcriptions, NLP solve, mesh refinement.

    from ski_ocp.ocp import OCP, LGR, solve, interval_defects
"""

from ski_ocp.ocp.collocation import LGR, HermiteSimpson, Trapezoidal, Transcription
from ski_ocp.ocp.mesh import Mesh, RefinementResult, refine
from ski_ocp.ocp.solve import (CollocationNLP, IntervalDefects, Resimulation, Solution,
                               interval_defects, jit_available, resimulate, solve, transcribe)
from ski_ocp.ocp.statement import OCP, CanonicalOCP, Variable

__all__ = ["OCP", "CanonicalOCP", "Variable", "LGR", "HermiteSimpson", "Trapezoidal",
           "Transcription", "Mesh", "refine", "RefinementResult", "CollocationNLP", "Solution",
           "IntervalDefects", "Resimulation", "interval_defects", "resimulate", "solve",
           "transcribe", "jit_available"]
