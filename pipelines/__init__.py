"""Pipelines: each figure a package (config, tasks, figures, checks), or a module if small.

One BLAS thread per process, set before numpy is first imported (``python -m pipelines.x``
imports this package first): the parallelism is across tasks, and a multi-threaded BLAS sums in
another order than the single-threaded one of the joblib workers, so the tables of n_jobs = 1
would differ from those of n_jobs = 2 in the last bits. An explicit setting in the environment
wins.
"""

import os

for _variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")
