"""Reading and writing hitchtrack data files: paths (CSV, GeoJSON, KML), study results.

Paths: :func:`read_path` / :func:`read_paths` read any path file (:mod:`.path_files`);
:func:`write_path_csv` and :func:`write_path_geojson` write them; :func:`resolve_paths` turns
command-line items into named paths. Study results are in :mod:`.results`.
"""

from hitchtrack.io.geojson import read_path_geojson, read_paths_geojson, write_path_geojson
from hitchtrack.io.kml import read_path_kml, read_paths_kml
from hitchtrack.io.path_csv import read_path_csv, write_path_csv
from hitchtrack.io.path_files import PATH_FORMATS, read_path, read_paths
from hitchtrack.io.path_specs import parse_path_spec
from hitchtrack.io.paths import (
    PathSummary,
    TransitionInfo,
    format_path_table,
    path_set_json,
    resolve_paths,
    summarize_paths,
)

__all__ = [
    "PATH_FORMATS",
    "PathSummary",
    "TransitionInfo",
    "format_path_table",
    "parse_path_spec",
    "path_set_json",
    "read_path",
    "read_path_csv",
    "read_path_geojson",
    "read_path_kml",
    "read_paths",
    "read_paths_geojson",
    "read_paths_kml",
    "resolve_paths",
    "summarize_paths",
    "write_path_csv",
    "write_path_geojson",
]
