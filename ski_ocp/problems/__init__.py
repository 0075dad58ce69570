"""Problem files: the schema (``schema.py``), reading YAML with ``extends:`` and ``--set``
overrides (``loading.py``), and the named problems shipped with the package (``named/``)."""

from ski_ocp.problems.loading import (
                                      PROBLEMS_DIR,
                                      apply_overrides,
                                      check_files,
                                      load,
                                      load_raw,
                                      locate,
                                      named_problems,
                                      parse_assignment,
                                      validate,
)
from ski_ocp.problems.schema import (
                                      Calibration,
                                      JumperProblem,
                                      SkierProblem,
                                      problem_schema,
)

__all__ = ["PROBLEMS_DIR", "apply_overrides", "check_files", "load", "load_raw", "locate",
           "named_problems", "parse_assignment", "validate", "Calibration", "JumperProblem",
           "SkierProblem", "problem_schema"]
