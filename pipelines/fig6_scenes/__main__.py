"""``python -m pipelines.fig6_scenes``: its Hydra entry (see the package docstring)."""

from pipelines.fig6_scenes import main

main()
