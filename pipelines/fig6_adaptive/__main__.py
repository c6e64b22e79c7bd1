"""``python -m pipelines.fig6_adaptive``: its Hydra entry (see the package docstring)."""

from pipelines.fig6_adaptive import main

main()
