"""The beta-per-kind pipeline on its smoke preset: the table, the figure, the claim."""

from __future__ import annotations

import numpy as np
from conftest import smoke_config

from pipelines import beta_per_kind


def test_the_smoke_run_infers_a_beta_per_kind_for_every_r_star(tmp_path):
    config = beta_per_kind.validate(smoke_config("beta_per_kind", tmp_path, "n_jobs=1"))
    results = beta_per_kind.run(config)["results"]
    events = 2 * config.events_per_kind
    assert len(results) == config.n_ground_truths * (events + 1)
    assert set(results["kind"]) == {"none", *beta_per_kind.config.KINDS}
    low, high = config.beta_grid.start, config.beta_grid.stop
    for kind in beta_per_kind.config.KINDS:
        column = results[f"beta_mean_{kind}"]
        assert column.between(low, high).all()
        prior = results[results["event"] == 0][f"beta_mean_{kind}"]
        np.testing.assert_allclose(prior, (low + high) / 2)  # the grid's uniform prior
    assert results.groupby("event")["angle_deg"].mean().iloc[-1] < 90
    [claim] = beta_per_kind.claims({"results": results})
    assert claim.evidence.startswith(f"after {events} events")
    assert list(beta_per_kind.plot({"results": results})) == ["beta_per_kind"]
