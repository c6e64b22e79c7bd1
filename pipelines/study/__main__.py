"""``python -m pipelines.study``: the study's server (pipelines/study/serve.py)."""

from pipelines.study.serve import main

main()
