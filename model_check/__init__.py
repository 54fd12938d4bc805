"""The drivers of the reference model: the command line (and, to come, the explorer)."""
