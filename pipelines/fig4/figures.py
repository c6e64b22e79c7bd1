"""Figure 4's figures, drawn from its table alone: the hard runs (fig4) and the soft ones
(fig4_soft, Appendix C)."""

from __future__ import annotations

from pipelines.fig4.config import METRICS
from pipelines.fig4.tasks import summary
from pipelines.framework import lazy

pd = lazy("pandas")


def plot(tables: dict[str, pd.DataFrame]) -> dict:
    from pipelines.plots.fig4 import active_learning_curves

    results = tables["results"]
    figures = {}
    for variant, name in (("hard", "fig4"), ("soft", "fig4_soft")):
        if (results["variant"] == variant).any():
            curves = curves_of(summary(results, variant))
            fig, _ = active_learning_curves(curves, soft=variant == "soft")
            figures[name] = fig
    return figures


def curves_of(table: pd.DataFrame):
    """Arrays for :func:`pipelines.plots.fig4.active_learning_curves`."""
    curves = {}
    for method, rows in table.groupby("method", sort=False):
        rows = rows.sort_values("iteration")
        curves[method] = {
            metric: (rows[f"{metric}_mean"].to_numpy(),
                     rows[f"{metric}_stderr"].fillna(0).to_numpy())
            for metric in (*METRICS, "chose_demonstration")
        }
        curves[method]["iteration"] = rows["iteration"].to_numpy()
    return curves
