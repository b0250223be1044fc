"""Bundled data files (YAML): the machine, its hydraulics and the scenarios."""
