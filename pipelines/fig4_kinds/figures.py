"""fig4_kinds' figure, drawn from its table alone."""

from __future__ import annotations

from pipelines.fig4_kinds.config import ALL_KINDS_METHODS
from pipelines.fig4_kinds.tasks import curves_of, kind_shares
from pipelines.framework import lazy

pd = lazy("pandas")


def plot(tables: dict[str, pd.DataFrame]) -> dict:
    from pipelines.plots.fig4_kinds import kinds_curves

    results = tables["results"]
    shares = {}
    for method in [m for m in ALL_KINDS_METHODS if m in set(results["method"])]:
        table = kind_shares(results, method)
        shares[method] = (table.index.to_numpy(),
                          {kind: table[kind].to_numpy() for kind in table.columns})
    fig, _ = kinds_curves(curves_of(results), shares)
    return {"fig4_kinds": fig}
