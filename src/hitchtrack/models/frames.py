"""The robot frame: where a point fixed to the robot is in the world (one formula for all)."""

from __future__ import annotations

from typing import Any

from hitchtrack.laws._numeric import kernel

__all__ = ["body_point"]


@kernel
def body_point(x: Any, y: Any, cos_heading: Any, sin_heading: Any, forward: Any,
               left: Any) -> tuple[Any, Any]:
    """World position of the point (forward, left) of a robot whose origin is at (x, y).

    ``(x + forward cos ψ − left sin ψ, y + forward sin ψ + left cos ψ)`` [m], with the
    heading ψ given by its cosine and sine. Arithmetic only, so it also serves symbolic
    (CasADi) and array arguments; the implement point I is ``body_point(O, ψ, I_s, I_y)``.
    """
    return (x + forward * cos_heading - left * sin_heading,
            y + forward * sin_heading + left * cos_heading)
