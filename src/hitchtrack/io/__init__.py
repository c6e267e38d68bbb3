"""Reading and writing hitchtrack data files (paths as CSV; study results in :mod:`.results`)."""

from hitchtrack.io.paths import read_path_csv, write_path_csv

__all__ = ["read_path_csv", "write_path_csv"]
