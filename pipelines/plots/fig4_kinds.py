"""Beyond the paper: credible-set volume, max and average regret per iteration for Figure 4's
methods and for active selection among all feedback kinds, and which kind the latter asks.

Input convention: ``curves[method][metric] = (mean, standard_error)``, each an array of shape
``(iterations,)``, with ``curves[method]["iteration"]`` the matching iteration numbers;
``iterations`` (shape ``(asked,)``) and ``shares[kind]`` (same shape) the share of the
all-kinds runs asking each kind at each iteration (summing to one over the kinds).
"""

from __future__ import annotations

import numpy as np
from matplotlib import colormaps

from rrc.feedback import KINDS
from rrc.plotting.style import COLORS, mean_and_band, new_figure

ALL_KINDS = "#d62728"
PANELS = (
    ("volume", "credible-set volume"),
    ("max_regret", "max regret (held-out)"),
    ("avg_regret", "expected regret (held-out)"),
)
LABELS = {"demonstrations": "demonstrations", "comparisons": "comparisons", "both": "both",
          "all_kinds": "all kinds"}


def kinds_curves(curves: dict, iterations: np.ndarray, shares: dict):
    """Draw the four panels; returns ``(fig, axes)`` with ``axes`` of shape (4,)."""
    if not curves:
        raise ValueError("curves is empty; allowed: at least one method's curves")
    iterations = np.asarray(iterations)
    for kind, share in shares.items():
        if np.shape(share) != iterations.shape:
            raise ValueError(f"shares[{kind!r}] has shape {np.shape(share)}; allowed: the shape "
                             f"of iterations, {iterations.shape}")
    fig, axes = new_figure(1, 4, panel_size=(3.3, 2.9))
    methods = [m for m in LABELS if m in curves] + [m for m in curves if m not in LABELS]
    colours = {**COLORS, "all_kinds": ALL_KINDS}
    for ax, (metric, title) in zip(axes[:3], PANELS, strict=True):
        for method in methods:
            curve = curves[method]
            mean, stderr = curve[metric]
            mean_and_band(ax, curve["iteration"], mean, stderr, colours.get(method, "k"),
                          LABELS.get(method, method))
        ax.set_title(title, fontsize="medium")
        ax.set_xlabel("iteration")
    axes[0].set_yscale("log")
    # regret ends three decades below its start, and exactly 0 for some methods: a symmetric log
    # axis (linear below 1e-3) shows the late differences that a linear one flattens
    for ax in axes[1:3]:
        ax.set_yscale("symlog", linthresh=1e-3)
    axes[0].legend(frameon=False, fontsize="small")
    stacked = axes[3]
    palette = colormaps["tab10"]
    bottom = np.zeros(iterations.shape)
    for kind, share in shares.items():
        share = np.asarray(share, dtype=float)
        # a kind keeps its colour from figure to figure: its place in Table 1's order
        index = KINDS.index(kind) if kind in KINDS else len(KINDS)
        stacked.bar(iterations, share, bottom=bottom, color=palette(index % 10),
                    label=kind.replace("_", " "), width=0.8)
        bottom += share
    stacked.set_ylim(0, 1.0)
    stacked.set_title('"all kinds": kind asked (share of runs)', fontsize="medium")
    stacked.set_xlabel("iteration")
    if shares:
        stacked.legend(frameon=False, fontsize="x-small", loc="upper left",
                       bbox_to_anchor=(1.0, 1.0))
    ticks = np.unique(np.concatenate([c["iteration"] for c in curves.values()]))
    for ax in axes:
        ax.set_xticks(ticks)
        ax.tick_params(labelsize="small")
    fig.suptitle("Active selection among every feedback kind (soft, information gain)")
    return fig, axes
