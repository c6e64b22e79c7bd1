"""The paper's visual conventions, shared by every figure module.

Colours follow the paper: demonstrations purple, comparisons cyan, both orange (Fig. 4), the
naive robot grey and the metareasoning robot orange (Fig. 5), the true reward or trajectory
green. Figure modules take data and return ``(fig, axes)``; they never show or save. Saving is
done once, by the pipeline framework, through :func:`save_figure`.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from rrc.io import atomic_path

DEMONSTRATIONS = "#7b3fa0"
COMPARISONS = "#17becf"
BOTH = "#ff7f0e"
NAIVE = "#7f7f7f"
METAREASONING = "#ff7f0e"
TRUE = "#2ca02c"
FEASIBLE = "#ff7f0e"
INFEASIBLE = "#d9d9d9"
NEUTRAL = "#404040"

COLORS = {
    "demonstrations": DEMONSTRATIONS,
    "comparisons": COMPARISONS,
    "both": BOTH,
    "naive": NAIVE,
    "metareasoning": METAREASONING,
    "true": TRUE,
    "feasible": FEASIBLE,
    "infeasible": INFEASIBLE,
    "neutral": NEUTRAL,
}

PANEL_SIZE = (4.0, 3.2)
DPI = 150


def new_figure(
    nrows: int = 1,
    ncols: int = 1,
    *,
    panel_size: tuple[float, float] = PANEL_SIZE,
    squeeze: bool = True,
    **subplot_kw,
) -> tuple[Figure, Axes | np.ndarray]:
    """A figure with a grid of panels, like ``plt.subplots`` but outside pyplot's global state.

    The figure is not registered with pyplot, so it needs no ``plt.close`` and never shows up
    on screen. ``panel_size`` is the (width, height) in inches of one panel; ``subplot_kw``
    goes to every panel (e.g. ``projection="3d"``). Returns ``(fig, axes)`` with ``axes``
    squeezed like ``plt.subplots`` (a single Axes for 1 x 1) unless ``squeeze=False``.
    """
    if nrows < 1 or ncols < 1:
        raise ValueError(f"nrows, ncols: got {nrows}, {ncols}; allowed: integers >= 1")
    width, height = panel_size
    fig = Figure(figsize=(width * ncols, height * nrows), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=squeeze, subplot_kw=subplot_kw or None)
    return fig, axes


def mean_and_band(
    ax: Axes,
    x: np.ndarray,
    mean: np.ndarray,
    stderr: np.ndarray,
    color: str,
    label: str | None = None,
    *,
    alpha: float = 0.2,
) -> Axes:
    """Draw ``mean`` against ``x`` as a line with a shaded band ``mean +/- stderr``.

    All three arrays have shape ``(n_points,)``; nan stderr draws no band there.
    """
    x, mean, stderr = (np.asarray(a, dtype=float) for a in (x, mean, stderr))
    if not (x.shape == mean.shape == stderr.shape) or x.ndim != 1:
        raise ValueError(
            f"x, mean, stderr: got shapes {x.shape}, {mean.shape}, {stderr.shape}; "
            "allowed: equal one-dimensional shapes"
        )
    ax.plot(x, mean, color=color, label=label, linewidth=2)
    ax.fill_between(x, mean - stderr, mean + stderr, color=color, alpha=alpha, linewidth=0)
    return ax


def save_figure(fig: Figure, stem: str | os.PathLike, *, dpi: int = DPI) -> list[Path]:
    """Save ``fig`` as ``<stem>.png`` and ``<stem>.pdf``, each atomically (temporary + rename).

    The figure's layout engine (constrained layout) runs once, for the PNG; the PDF is drawn
    with the panel positions it found (running the layout again costs about as much as drawing
    the figure). Returns the two paths written.
    """
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    written = []
    engine = fig.get_layout_engine()
    try:
        for extension in ("png", "pdf"):
            path = stem.with_name(f"{stem.name}.{extension}")
            with atomic_path(path) as temporary:
                fig.savefig(temporary, format=extension, dpi=dpi)
            written.append(path)
            fig.set_layout_engine("none")  # keep the positions laid out for the PNG
    finally:
        fig.set_layout_engine(engine)
    return written
