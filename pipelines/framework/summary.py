"""Tables of means and standard errors over ground-truth rewards, for figures and claims.

The statistics themselves are :mod:`rrc.stats`; this turns a tidy results table (one row per
ground-truth reward and condition) into one row per condition.
"""

from __future__ import annotations

from collections.abc import Sequence

from pipelines.framework.lazymodule import lazy
from rrc import stats

pd = lazy("pandas")


def summarize(frame: pd.DataFrame, by: Sequence[str], columns: Sequence[str]) -> pd.DataFrame:
    """Mean and standard error over the rows of each group (the ground-truth rewards).

    Returns one row per group of ``by``, with ``<column>_mean`` and ``<column>_stderr`` for each
    of ``columns`` (stderr nan for a group of one row, see :func:`rrc.stats.stderr`) and
    ``count``, the group's size.
    """
    rows = []
    for key, group in frame.groupby(list(by), sort=True):
        key = key if isinstance(key, tuple) else (key,)
        estimate = stats.mean_and_stderr(group[list(columns)].to_numpy(float))
        row = dict(zip(by, key, strict=True))
        for column, mean, stderr in zip(columns, estimate.mean, estimate.stderr, strict=True):
            row[f"{column}_mean"], row[f"{column}_stderr"] = float(mean), float(stderr)
        row["count"] = len(group)
        rows.append(row)
    return pd.DataFrame(rows)
