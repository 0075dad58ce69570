"""``python -m ski_ocp``: the ``ski-ocp`` command line."""

import sys

from ski_ocp.app.cli import main

sys.exit(main())
