"""``python -m pipelines.beta_per_kind``: its Hydra entry (see the package docstring)."""

from pipelines.beta_per_kind import main

main()
