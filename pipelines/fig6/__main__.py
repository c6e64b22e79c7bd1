"""``python -m pipelines.fig6``: its Hydra entry (see the package docstring)."""

from pipelines.fig6 import main

main()
