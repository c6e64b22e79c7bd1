"""Figure 2's claims, checked on its tables (on every job of a merged multirun)."""

from __future__ import annotations

from pipelines.fig2.config import FIGURE
from pipelines.fig2.study import STAGES
from pipelines.fig2.tasks import split_jobs
from pipelines.framework import Claim, lazy

pd = lazy("pandas")


def _stage_counts(results: pd.DataFrame) -> dict[str, int]:
    return results.groupby("stage", sort=False)["feasible_count"].first().to_dict()


def _shrinks(tables) -> tuple[bool, str]:
    counts = _stage_counts(tables["results"])
    total = len(tables["octant"])
    sizes = [total] + [counts[stage] for stage in STAGES]
    passed = all(a > b for a, b in zip(sizes, sizes[1:], strict=False)) and sizes[-1] > 0
    return passed, "feasible thetas: " + " -> ".join(
        f"{n} ({label})" for n, label in zip(sizes, ("all", *STAGES), strict=True))


def _proxy_ambiguous(tables) -> tuple[bool, str]:
    results = tables["results"]
    rows = results[(results["stage"] == "proxy") & (results["role"] == "test")]
    passed = bool((rows["n_distinct_trajectories"] > 1).any())
    parts = [f"{row.environment}: {row.n_distinct_trajectories} distinct, max regret "
             f"{row.max_regret:.4f}" for row in rows.itertuples()]
    return passed, "F_proxy in the test environments: " + "; ".join(parts)


def _comparison_exact(tables) -> tuple[bool, str]:
    results = tables["results"]
    rows = results[results["stage"] == "comparison"]
    passed = bool(len(rows)) and bool(
        ((rows["n_distinct_trajectories"] == 1) & (rows["true_trajectory_share"] == 1.0)).all())
    parts = [f"{row.environment}: {row.n_distinct_trajectories} distinct, share of theta*'s "
             f"{row.true_trajectory_share:.2f}" for row in rows.itertuples()]
    return passed, f"{int(rows['feasible_count'].iloc[0])} feasible thetas; " + "; ".join(parts)


def _proxy_fits_training_only(tables) -> tuple[bool, str]:
    results = tables["results"]
    proxy = results[results["stage"] == "proxy"]
    training = proxy[proxy["role"] == "training"]
    fits = bool((training["true_trajectory_share"] == 1.0).all())
    queries = tables["queries"]
    shown = queries[queries["stage"] == "proxy"].pivot(index="environment", columns="shown_as",
                                                       values="trajectory")
    same = bool((shown["proxy"] == shown["true"]).all())
    search = tables["search"]
    chosen = search[search["chosen"]]
    evidence = (f"training: every theta of F_proxy plans theta*'s trajectory: {fits}; the "
                f"proxy's trajectory is theta*'s: {same}; proxy regret under theta* summed over "
                f"the test environments {float(chosen['proxy_test_regret'].iloc[0]):.4f}")
    return fits and same and float(chosen["proxy_test_regret"].iloc[0]) > 0, evidence


def claims(tables: dict[str, pd.DataFrame]) -> list[Claim]:
    checks = [
        ("D-1: the proxy reproduces theta*'s trajectories in the training environments but not "
         "in a test environment", _proxy_fits_training_only),
        ("each feedback (proxy, improvement, comparison) shrinks the feasible set", _shrinks),
        ("the thetas of F_proxy plan more than one distinct trajectory in some test environment",
         _proxy_ambiguous),
        ("after the comparison every feasible theta plans theta*'s trajectory (same features) in "
         "all four environments", _comparison_exact),
    ]
    jobs = split_jobs(tables)

    def every_job(check):
        outcomes = [(label, *check(job_tables)) for label, job_tables in jobs]
        return (all(passed for _, passed, _ in outcomes),
                "; ".join(label + evidence for label, _, evidence in outcomes))

    return [Claim.check(FIGURE, text, lambda check=check: every_job(check))
            for text, check in checks]
