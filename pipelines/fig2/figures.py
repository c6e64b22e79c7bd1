"""Figure 2's figure, drawn from its tables alone (of the first job, for a merged multirun)."""

from __future__ import annotations

from pipelines.fig2.config import FIGURE
from pipelines.fig2.tasks import split_jobs
from pipelines.framework import lazy

pd = lazy("pandas")


def plot(tables: dict[str, pd.DataFrame]) -> dict:
    """The figure of the run (of the first job, for a merged multirun)."""
    from pipelines.plots.fig2 import plot_figure2

    fig, _ = plot_figure2(split_jobs(tables)[0][1])
    return {FIGURE: fig}
