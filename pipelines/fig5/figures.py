"""Figure 5's figure, drawn from its tables alone."""

from __future__ import annotations

from pipelines.fig5.config import FIGURE
from pipelines.fig5.tasks import mean_regret
from pipelines.framework import lazy

pd = lazy("pandas")


def plot(tables: dict[str, pd.DataFrame]) -> dict:
    from pipelines.plots.fig5 import plot_figure5

    fig, _ = plot_figure5(tables["scenes"], tables["beliefs"], mean_regret(tables["results"]))
    return {FIGURE: fig}
