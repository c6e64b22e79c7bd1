"""``python -m pipelines.fig4_kinds``: its Hydra entry (see the package docstring)."""

from pipelines.fig4_kinds import main

main()
