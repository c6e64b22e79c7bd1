"""The adaptive robot's figure, drawn from its tables alone."""

from __future__ import annotations

from pipelines.fig6_adaptive.config import FIGURE
from pipelines.fig6_adaptive.tasks import grouped_mean_and_stderr, regret_summary
from pipelines.framework import lazy

pd = lazy("pandas")


def plot(tables: dict[str, pd.DataFrame]) -> dict:
    from pipelines.plots.fig6 import plot_adaptive

    fixed_mean, fixed_stderr, inferred_mean, inferred_stderr = regret_summary(tables["results"])
    posterior_mean, posterior_stderr = grouped_mean_and_stderr(
        tables["concentration"], ["beta0_star", "n_events"], "beta0_posterior_mean"
    )
    posterior_mean = posterior_mean.unstack("n_events")
    fig, _ = plot_adaptive(
        beta0_grid=fixed_mean.columns.to_numpy(float),
        beta0_star=fixed_mean.index.to_numpy(float),
        fixed_mean=fixed_mean.to_numpy(),
        fixed_stderr=fixed_stderr.to_numpy(),
        adaptive_mean=inferred_mean.loc[fixed_mean.index].to_numpy(),
        adaptive_stderr=inferred_stderr.loc[fixed_mean.index].to_numpy(),
        events=posterior_mean.columns.to_numpy(float),
        posterior_mean=posterior_mean.to_numpy(),
        posterior_stderr=posterior_stderr.unstack("n_events").to_numpy(),
    )
    return {FIGURE: fig}
