"""``python -m ski_ocp``: the ``ski-ocp`` command line."""

from ski_ocp.app.cli import entry

entry()
