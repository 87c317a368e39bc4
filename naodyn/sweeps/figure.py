"""``sweep.png``: a sweep's metrics over its most influential parameters (matplotlib, no pyplot).

A parameter's influence is the magnitude of its Spearman rank correlation with ``max_abs_error_rad`` over the walks
that ran (:func:`influence`; a constant column or fewer than three walks: no correlation). The figure has one column
per parameter — the :data:`TOP` most influential, strongest first (the sample index when nothing is varied) — and one
row per metric (max and RMS tracking error, peak τ/limit, minimum ZMP margin); admissible walks are green,
inadmissible ones red; the title counts the walks that diverged or that the gait rejected.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from scipy.stats import rankdata

from naodyn.fileio.outputs import atomic_file

#: How many parameters the figure shows.
TOP = 3
#: The metric the parameters are ranked by.
RANKED_BY = "max_abs_error_rad"
#: The plotted metrics: column, axis label, scale to the label's unit.
PANELS = (
    ("max_abs_error_rad", "max |error| (mrad)", 1e3),
    ("rms_error_rad", "RMS error (mrad)", 1e3),
    ("peak_tau_to_limit", "peak |τ| / limit", 1.0),
    ("zmp_min_margin_mm", "min ZMP margin (mm)", 1.0),
)


def numbers(column: Sequence[str]) -> np.ndarray:
    """A CSV column as floats (empty → NaN); a column of names (``gait.first_support``) as their sorted codes."""
    try:
        return np.array([float(x) if x else np.nan for x in column])
    except ValueError:
        names = sorted(set(column))
        return np.array([float(names.index(x)) for x in column])


def _spearman(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman's ρ of x and y (NaN for fewer than three points or a constant one)."""
    if len(x) < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return float("nan")
    return float(np.corrcoef(rankdata(x), rankdata(y))[0, 1])


def influence(columns: dict[str, np.ndarray], parameters: Sequence[str]) -> list[tuple[str, float]]:
    """(parameter column, Spearman ρ with :data:`RANKED_BY`) over the walks that ran, strongest |ρ| first (NaN
    last, then in the spec's order)."""
    ran = np.isfinite(columns[RANKED_BY])
    rho = [(p, _spearman(columns[p][ran], columns[RANKED_BY][ran])) for p in parameters]
    return sorted(rho, key=lambda pr: -abs(pr[1]) if np.isfinite(pr[1]) else np.inf)


def sweep_figure(
    header: Sequence[str], rows: Sequence[Sequence[str]], parameters: Sequence[str], path: str | Path | None = None
) -> Figure:
    """The figure of a sweep's CSV ``header`` and ``rows`` whose varied parameters are the columns ``parameters``
    (module docstring); written as a PNG to ``path`` when given."""
    raw = {name: [r[i] for r in rows] for i, name in enumerate(header)}
    columns = {name: numbers(raw[name]) for name in ["sample", *parameters, *(p[0] for p in PANELS)]}
    ranked = influence(columns, parameters)
    shown = [p for p, _ in ranked[:TOP]] or ["sample"]
    rho = dict(ranked)
    admissible = np.array([x == "True" for x in raw["admissible"]])
    diverged = sum(x == "True" for x in raw["diverged"])
    rejected = sum(bool(x) for x in raw["rejected"])
    fig = Figure(figsize=(3.6 * len(shown) + 0.8, 9.0))
    # fixed margins: constrained layout measured half the time of a 64-walk sweep's figure
    fig.subplots_adjust(
        left=0.8 / (3.6 * len(shown) + 0.8), right=0.98, bottom=0.07, top=0.92, wspace=0.25, hspace=0.12
    )
    axes = fig.subplots(len(PANELS), len(shown), squeeze=False, sharex="col")
    for j, p in enumerate(shown):
        for i, (metric, label, scale) in enumerate(PANELS):
            ax = axes[i, j]
            y = columns[metric] * scale
            for ok, colour, name in ((True, "tab:green", "admissible"), (False, "tab:red", "inadmissible")):
                pick = (admissible == ok) & np.isfinite(y)
                if pick.any():
                    ax.scatter(columns[p][pick], y[pick], s=12, color=colour, label=name)
            ax.grid(True, linewidth=0.3)
            if j == 0:
                ax.set_ylabel(label)
        axes[-1, j].set_xlabel(p)
        if p in rho:
            axes[0, j].set_title(f"Spearman ρ = {rho[p]:.2f} with max |error|", fontsize=9)
    if np.isfinite(columns[PANELS[0][0]]).any():
        axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"{len(rows)} walks: {diverged} diverged, {rejected} rejected by the gait")
    if path is not None:
        with atomic_file(path) as tmp:
            fig.savefig(tmp, dpi=90, format="png")
    return fig
