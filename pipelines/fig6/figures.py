"""Figure 6's figure, drawn from the merged table alone."""

from __future__ import annotations

from pipelines.fig6.config import FIGURE
from pipelines.fig6.tasks import curves_by_column, stderr_by_column
from pipelines.framework import lazy

pd = lazy("pandas")


def plot(tables: dict[str, pd.DataFrame]) -> dict:
    from pipelines.plots.fig6 import plot_misspecification

    results = tables["results"]
    kl, regret = curves_by_column(results, "kl"), curves_by_column(results, "expected_regret")
    fig, _ = plot_misspecification(
        beta0_grid=kl.columns.to_numpy(float),
        beta0_star=kl.index.to_numpy(float),
        kl_mean=kl.to_numpy(),
        kl_stderr=stderr_by_column(results, "kl").to_numpy(),
        regret_mean=regret.to_numpy(),
        regret_stderr=stderr_by_column(results, "expected_regret").to_numpy(),
    )
    return {FIGURE: fig}
