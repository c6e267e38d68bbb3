"""Reading and writing hitchtrack data files (paths as CSV; study results in :mod:`.results`)."""

from hitchtrack.io.paths import (
    PathSummary,
    TransitionInfo,
    format_path_table,
    path_set_json,
    read_path_csv,
    resolve_paths,
    summarize_paths,
    write_path_csv,
)

__all__ = [
    "PathSummary",
    "TransitionInfo",
    "format_path_table",
    "path_set_json",
    "read_path_csv",
    "resolve_paths",
    "summarize_paths",
    "write_path_csv",
]
