"""Design figure: each variable of one or more designs normalised to its bounds,
u = (x - lower) / (upper - lower), so 0 and 1 are the bounds; values are written beside it."""
from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..evaluation import Variable
from ._common import BENCHMARK_COLOUR, DESIGN_COLOUR, SERIES_COLOURS, new_figure, save, styled

MARKERS = ("o", "D", "s", "^", "v")


def normalised(variables: Sequence[Variable], x: Sequence[float]) -> np.ndarray:
    """``x`` mapped to [0, 1] per variable (outside when ``x`` lies outside the bounds)."""
    lower = np.array([v.lower for v in variables])
    upper = np.array([v.upper for v in variables])
    return (np.asarray(x, dtype=float) - lower) / (upper - lower)


@styled
def plot_design(variables: Sequence[Variable], designs: Mapping[str, Sequence[float]],
                path: str | Path | None = None, *, title: str | None = None):
    """Dot plot of ``designs`` (label -> x, first the chosen design, then e.g. ``benchmark``)
    against the bounds of ``variables``. A label containing "benchmark" is drawn in the benchmark
    colour. Returns the figure, saved to ``path`` if given."""
    if not designs:
        raise ValueError("no design to plot")
    for label, x in designs.items():
        if len(x) != len(variables):
            raise ValueError(f"design {label!r} has {len(x)} values for {len(variables)} variables")
    n = len(variables)
    fig = new_figure(8.0, max(3.0, 0.26 * n + 1.4))
    ax, table = fig.subplots(1, 2, sharey=True, gridspec_kw={"width_ratios": (3.0, 0.5 + 0.55 * (len(designs) + 1)),
                                                                "wspace": 0.0})
    rows = np.arange(n)[::-1]
    ax.axvspan(0.0, 1.0, color="0.93", zorder=0, label="bounds")
    series = iter(SERIES_COLOURS[2:] * 4)
    columns = []
    for i, (label, x) in enumerate(designs.items()):
        colour = BENCHMARK_COLOUR if "benchmark" in label.lower() else DESIGN_COLOUR if i == 0 else next(series)
        u = normalised(variables, x)
        ax.scatter(u, rows, color=colour, marker=MARKERS[i % len(MARKERS)], s=28, zorder=3 + i, label=label)
        columns.append((label, colour, x))
    if len(designs) >= 2:
        first, second = (normalised(variables, x) for x in list(designs.values())[:2])
        ax.hlines(rows, np.minimum(first, second), np.maximum(first, second), color="0.6", linewidth=0.8, zorder=1)
    ax.set_yticks(rows, [f"{v.name} ({v.unit})" if v.unit else v.name for v in variables])
    ax.set_ylim(-0.7, n - 0.3)
    every = np.concatenate([normalised(variables, x) for x in designs.values()])
    ax.set_xlim(min(-0.05, float(every.min()) - 0.05), max(1.05, float(every.max()) + 0.05))
    ax.set_xlabel("position within bounds (0 = lower, 1 = upper)")
    ax.grid(axis="y", alpha=0.15)
    _value_columns(table, variables, rows, columns)
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncols=len(designs) + 1, frameon=False)
    if title:
        fig.suptitle(title)
    if path is not None:
        save(fig, path)
    return fig


def _value_columns(table, variables, rows, columns) -> None:
    """The actual values and the bounds as text columns on the axes ``table``."""
    table.set_axis_off()
    table.set_xlim(0.0, len(columns) + 1.6)
    top = rows.max() + 0.9
    for j, (label, colour, x) in enumerate(columns):
        table.text(j + 0.1, top, label.split()[0][:10], ha="left", va="bottom", fontsize=7, color=colour)
        for row, value in zip(rows, x):
            table.text(j + 0.1, row, format_value(value), ha="left", va="center", fontsize=7, color=colour)
    j = len(columns)
    table.text(j + 0.1, top, "bounds", ha="left", va="bottom", fontsize=7, color="0.4")
    for row, v in zip(rows, variables):
        table.text(j + 0.1, row, f"{format_value(v.lower)} - {format_value(v.upper)}", ha="left", va="center",
                   fontsize=7, color="0.4")


def format_value(value: float) -> str:
    """Four significant figures, without exponents for the usual magnitudes (32,500 not 3.25e+04)."""
    value = float(value)
    if 1e3 <= abs(value) < 1e9:
        return f"{value:,.0f}"
    return f"{value:.4g}"
