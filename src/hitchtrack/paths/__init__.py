"""Reference paths: exact segments (straight, arc, clothoid) or sampled points.

Build a :class:`Path` with :meth:`Path.from_segments` or :meth:`Path.from_points`, then query
it by arc length s [m] (``position``, ``heading_at``, ``curvature_at``, ``segment_at``) or
project world points onto it (``project``, ``project_many``) to get Frenet coordinates
(s [m], d [m], + left). See ``docs/conventions.md`` for frames and signs.

Named paths and sets: :func:`validation_path`, :func:`field_path`, :func:`training_paths`,
:func:`evaluation_paths`, and :func:`path_set` by set name (``docs/paths.md``).
"""

from hitchtrack.paths.library import (
    PATH_SETS,
    evaluation_paths,
    field_path,
    path_set,
    training_paths,
    validation_path,
)
from hitchtrack.paths.path import FrenetPoint, Path, PathSamples, SegmentSpan
from hitchtrack.paths.segments import Arc, Clothoid, PathError, Segment, Straight

__all__ = [
    "PATH_SETS",
    "Arc",
    "Clothoid",
    "FrenetPoint",
    "Path",
    "PathError",
    "PathSamples",
    "Segment",
    "SegmentSpan",
    "Straight",
    "evaluation_paths",
    "field_path",
    "path_set",
    "training_paths",
    "validation_path",
]
