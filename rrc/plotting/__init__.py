"""Plotting helpers shared by every figure: the paper's colours, ``new_figure``,
``mean_and_band`` (a mean line and a standard-error band on an ``ax``) and ``save_figure``
(:mod:`rrc.plotting.style`). Per-figure layouts are experiments, not library code: they live
with the pipelines (``pipelines/plots/``)."""
