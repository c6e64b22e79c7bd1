"""Beyond the paper: INQUIRE's linear_combo protocol, the distance to the true reward against
queries, one line per rrc method, INQUIRE's own numbers beside them as points.

Input convention: ``panels[title]`` a frame with columns ``method``, ``query``, ``mean``,
``stderr`` (one row per method and query); ``inquire[name] = (distances, cpu_s)`` with
``distances`` at ``queries`` (shape ``(len(queries),)``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib import colormaps

from pipelines.plots.style import mean_and_band, new_figure

LABELS = {"preferences": "preferences", "binary": "binary", "corrections": "corrections",
          "all_kinds": "all kinds (information gain)",
          "all_kinds_regret": "all kinds (regret reduction)", "random_kind": "random kind",
          "inquire_no_demos": "INQUIRE's learner, no-demos",
          "inquire_preferences": "INQUIRE's learner, preferences",
          "inquire_corrections": "INQUIRE's learner, corrections",
          "inquire_binary": "INQUIRE's learner, binary"}
INQUIRE_MARKERS = {"no-demos": "o", "preferences": "s", "corrections": "^", "binary": "v"}


def distance_curves(panels: dict[str, pd.DataFrame], inquire: dict, queries):
    """One panel per entry of ``panels``; INQUIRE's points on the first, the legend on the
    last. Returns
    ``(fig, axes)`` with ``axes`` of shape (len(panels),)."""
    if not panels:
        raise ValueError("panels is empty; allowed: at least one panel of curves")
    fig, axes = new_figure(1, len(panels), panel_size=(4.2, 3.2), squeeze=False)
    axes = axes[0]
    palette = colormaps["tab10"]
    for ax, (title, table) in zip(axes, panels.items(), strict=True):
        methods = [m for m in LABELS if m in set(table["method"])]
        for index, method in enumerate(methods):
            curve = table[table["method"] == method].sort_values("query")
            mean_and_band(ax, curve["query"].to_numpy(), curve["mean"].to_numpy(),
                          curve["stderr"].to_numpy(), palette(index), LABELS[method])
        ax.set(title=title, xlabel="queries", ylabel="distance to w* (arccos / pi)")
    for name, (distances, _) in inquire.items():
        axes[0].plot(np.asarray(queries), np.asarray(distances), INQUIRE_MARKERS.get(name, "x"),
                     color="k", fillstyle="none", linestyle="none", label=f"INQUIRE {name}")
    # the last panel's upper right is empty late in the runs; the first's holds INQUIRE's points
    axes[-1].legend(*axes[0].get_legend_handles_labels(), frameon=False, fontsize="x-small",
                    loc="upper right")
    return fig, axes
