"""Pipelines: one module per figure, each a thin Hydra entry around run(cfg)."""
