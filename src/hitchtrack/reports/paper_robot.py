"""The table of the paper-robot search (``hitchtrack compare --study paper-robot``)."""

from __future__ import annotations

from hitchtrack.experiments.studies.paper_robot import (
    MATCH_FACTOR,
    METRIC_LABELS,
    PAPER_RATIOS,
    PLAUSIBLE_FACTOR,
    PaperRobotSearch,
    VariantResult,
    paper_values,
    variant_values,
)
from hitchtrack.reports.sweeps import _table

__all__ = ["format_paper_robot_table"]


def _row(result: VariantResult) -> list[str]:
    ratios = " ".join(f"{ratio:4.2f}" for ratio in result.ratios)
    bs, pr = variant_values(result.backstepping), variant_values(result.predictive)
    return [result.variant.label, result.variant.family, f"{bs[0]:.3f}/{bs[2]:.2f}",
            f"{pr[0]:.3f}/{pr[2]:.2f}", ratios, f"{result.distance:.2f}",
            "yes" if result.matches else ("" if result.plausible else "implausible")]


def format_paper_robot_table(search: PaperRobotSearch, *, top: int = 12) -> str:
    """The nominal row, the best of each family and the ``top`` closest variants overall."""
    ranked = search.ranked()
    families: dict[str, VariantResult] = {}
    for result in (result for result in ranked if result.plausible):
        families.setdefault(result.variant.family, result)
    nominal = [result for result in search.results if result.variant.family == "nominal"]
    header = ("variant", "family", "BS med/1st", "Pred med/1st",
              "ratios Pred/BS (" + ", ".join(METRIC_LABELS) + ")", "dist", "match")
    paper = ["paper (measured)", "", f"{paper_values('Backstepping')[0]:.3f}/"
             f"{paper_values('Backstepping')[2]:.2f}", f"{paper_values('Predictive')[0]:.3f}/"
             f"{paper_values('Predictive')[2]:.2f}",
             " ".join(f"{ratio:4.2f}" for ratio in PAPER_RATIOS), "0", ""]
    plausible = [result for result in search.results if result.plausible]
    matches = sum(result.matches for result in search.results)
    better = sum(result.ratios[0] < 1 and result.ratios[2] < 1 for result in plausible)
    lines = [f"paper-robot study: backstepping vs predictive, paper's experimental gains, FL, "
             f"validation path, damp grass, observer; {len(search.results)} variants, "
             f"{len(plausible)} plausible (backstepping within {PLAUSIBLE_FACTOR:g}x of the "
             f"paper's), {matches} of them with the seven ratios within {MATCH_FACTOR:g}x of "
             f"the paper's, {better} with the predictive median and 1st peak below "
             f"backstepping's"]
    lines += ["", "Closest plausible variant of each family:"]
    lines += _table(header, [paper, *(_row(result) for result in nominal),
                             *(_row(result) for family, result in families.items()
                               if family != "nominal")])
    lines += ["", f"The {top} closest variants:"]
    lines += _table(header, [_row(result) for result in ranked[:top]])
    lines += ["", "med/1st: median and 1st transition peak [m]; dist: mean |log(ratio / "
              "paper's ratio)| over the seven numbers (0 = the paper's ratios)."]
    return "\n".join(lines)
