"""``python -m pipelines.fig2``: the Hydra entry of Figure 2 (see the package docstring)."""

from pipelines.fig2 import main

main()
