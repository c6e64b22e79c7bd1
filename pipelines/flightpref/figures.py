"""FlightPref's figure, drawn from its tables alone."""

from __future__ import annotations

from pipelines.flightpref.config import FIGURE, PAPER, READINGS
from pipelines.flightpref.tasks import curves
from pipelines.framework import lazy

pd = lazy("pandas")


def plot(tables: dict[str, pd.DataFrame]) -> dict:
    from pipelines.plots.style import COLORS, mean_and_band, new_figure

    results = tables["results"]
    colours = {"action": COLORS["demonstrations"], "reward": COLORS["comparisons"],
               "mixed": COLORS["both"], "regression": COLORS["neutral"]}
    fig, axes = new_figure(1, 3, panel_size=(3.8, 3.2))
    labels = {"accuracy": "held-out accuracy", "l2": "L2 to the true reward",
              "regret": "regret on held-out sets"}
    for ax, metric in zip(axes, labels, strict=True):
        table = curves(results, metric)
        for reading in READINGS:
            part = table[table["reading"] == reading]
            if not part.empty:
                mean_and_band(ax, part["utterances"], part["mean"], part["stderr"],
                              colours[reading], reading)
        ax.set(xlabel="utterances observed", ylabel=labels[metric])
    for reading, value in PAPER.items():
        axes[0].axhline(value, color=colours[reading], linestyle=":", linewidth=1)
        axes[0].annotate(f"paper {reading} {value:.1%}", (1.0, value), xycoords=(
            "axes fraction", "data"), ha="right", va="bottom", fontsize=7,
            color=colours[reading])
    axes[0].axhline(1 / 3, color="grey", linestyle="--", linewidth=1, label="chance")
    axes[0].set_title("FlightPref eval games")
    axes[0].legend(fontsize=7, loc="lower left")
    return {FIGURE: fig}
