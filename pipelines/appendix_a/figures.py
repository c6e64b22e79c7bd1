"""Appendix A's figure, drawn from its tables alone."""

from __future__ import annotations

from pipelines.appendix_a.config import FIGURE
from pipelines.framework import lazy

pd = lazy("pandas")


def plot(tables: dict[str, pd.DataFrame]) -> dict:
    from pipelines.plots.appendix_a import plot_appendix_a

    fig, _ = plot_appendix_a(tables["curve"], tables["results"], tables["maxent"])
    return {FIGURE: fig}
