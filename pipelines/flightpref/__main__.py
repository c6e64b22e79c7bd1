"""``python -m pipelines.flightpref``: its Hydra entry (see the package docstring)."""

from pipelines.flightpref import main

main()
