"""``python -m pipelines.appendix_a``: its Hydra entry (see the package docstring)."""

from pipelines.appendix_a import main

main()
