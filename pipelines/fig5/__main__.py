"""``python -m pipelines.fig5``: its Hydra entry (see the package docstring)."""

from pipelines.fig5 import main

main()
