"""``python -m pipelines.fig4``: the Hydra entry of Figure 4 (see the package docstring)."""

from pipelines.fig4 import main

main()
