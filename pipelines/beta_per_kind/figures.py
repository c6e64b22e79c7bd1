"""The beta-per-kind figure's figure, drawn from its table alone."""

from __future__ import annotations

import rrc
from pipelines.beta_per_kind.config import FIGURE, KINDS
from pipelines.framework import lazy

pd = lazy("pandas")


def plot(tables: dict[str, pd.DataFrame]) -> dict:
    from pipelines.plots.style import COLORS, mean_and_band, new_figure

    results = tables["results"]
    fig, axes = new_figure(1, 2, panel_size=(3.6, 3.0))
    colours = {"comparison": COLORS["comparisons"], "demonstration": COLORS["demonstrations"]}
    for kind in KINDS:
        curves = results.pivot(index="true_index", columns="event", values=f"beta_mean_{kind}")
        mean, stderr = rrc.stats.mean_and_stderr(curves.to_numpy())
        mean_and_band(axes[0], curves.columns, mean, stderr, colours[kind], f"{kind}s")
    angles = results.pivot(index="true_index", columns="event", values="angle_deg")
    mean, stderr = rrc.stats.mean_and_stderr(angles.to_numpy())
    mean_and_band(axes[1], angles.columns, mean, stderr, COLORS["both"], "posterior mean")
    axes[0].set(xlabel="feedback events", ylabel="posterior mean beta",
                title="a beta per kind")
    axes[1].set(xlabel="feedback events", ylabel="angle to r* (degrees)", title="the reward")
    axes[0].legend()
    return {FIGURE: fig}
