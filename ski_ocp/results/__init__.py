"""Results as data: the record of a run, its files (JSON, CSV, atomic writes), its folder, and
the figure helpers the sports' plots share."""
