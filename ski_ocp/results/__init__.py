"""Results as data: the record of a run, its files (JSON, CSV, atomic writes), its folder, and
the figure helpers the sports' plots share."""

# the figure file formats (``--format``); here, not in ``figures.py``, so that the command line
# checks them without loading numpy or matplotlib
FORMATS = ("png", "svg", "pdf")
