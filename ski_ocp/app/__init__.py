"""The application shell: the ``ski-ocp`` command line, the run dispatch table, result
folders with their figures, sweeps (planning, chains, executors), the report, the benchmark,
progress display and the public Python API. The only layer that imports both sports."""
