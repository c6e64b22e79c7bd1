"""Issue 30's comparison (D-37): teacher x reading x learner, from the results table alone.

The figure ``linear_domain_inquire`` (:mod:`pipelines.linear_domain_inquire`, its own outputs)
draws and checks it in ``linear_combo``, the figure ``linear_domain_inquire_lds``
(:mod:`pipelines.linear_domain_inquire_lds`) in ``linear_dynamical_system``: the same table,
figure and claims, each under its own name (``figure``). The table is linear_domain's
``results`` with the columns of its axes
(``teacher``, ``reading``, ``candidates``). A learner is rrc's ``all_kinds`` or INQUIRE's
``inquire_no_demos``; a cell is one (teacher, reading, learner, candidates). Claims compare the
learners on the same (reward, run) pairs: the paired difference ``rrc - INQUIRE`` over them,
"at or below" when its mean is at most 2 SE above 0 (:data:`rrc.stats.NOISE_STDERRS`).
"""

from __future__ import annotations

import numpy as np

from pipelines.framework import Claim, ConfigError, Margin, lazy, margins_of, verdict
from pipelines.linear_domain import Config, comparison_config
from rrc.stats import NOISE_STDERRS, mean_and_stderr, paired_difference

pd = lazy("pandas")

FIGURE = "linear_domain_inquire"
ENTRIES = {"linear_combo": FIGURE, "linear_dynamical_system": "linear_domain_inquire_lds"}
"""Each domain's comparison: its figure, the entry ``python -m pipelines.<figure>`` with its own
outputs (D-42)."""


def validator(domain: str):
    """The ``validate(cfg)`` of ``domain``'s comparison (:data:`ENTRIES`): linear_domain's config
    with issue 30's axes allowed, any other domain refused in one line naming its own entry, so
    that no comparison run writes into another domain's results, figure or claims."""

    def validate(cfg) -> Config:
        config = comparison_config(cfg)
        if config.domain != domain:
            raise ConfigError(
                f"domain: got {config.domain}; allowed: {domain} in {ENTRIES[domain]} (the "
                f"comparison in {config.domain} is python -m pipelines.{ENTRIES[config.domain]}, "
                "its own outputs)")
        return config

    validate.__doc__ = (f"The comparison's config in ``{domain}``: another domain refused "
                        f"(:func:`{__name__}.validator`).")
    return validate

LEARNERS = {"all_kinds": "rrc", "inquire_no_demos": "INQUIRE"}
QUERIES = (1, 5, 10, 20)
PAIR = ["reward_index", "run"]


def _column(results: pd.DataFrame, name: str, default: str) -> pd.Series:
    return results[name] if name in results else pd.Series(default, index=results.index)


def cells(results: pd.DataFrame) -> pd.DataFrame:
    """The two learners' rows with columns ``learner``, ``teacher``, ``reading``,
    ``candidates`` (defaults where the table has no such axis)."""
    rows = results[results["method"].isin(list(LEARNERS))].copy()
    rows["learner"] = rows["method"].map(LEARNERS)
    rows["teacher"] = _column(rows, "teacher", "optimal")
    inquire = rows["learner"] == "INQUIRE"
    reading = _column(rows, "reading", "sample").copy()
    if "reading" not in results:
        reading[inquire] = "pairwise"
    rows["reading"] = reading
    candidates = _column(rows, "candidates", "subset").copy()
    candidates[inquire] = "full"
    rows["candidates"] = candidates
    return rows


KEYS = ["teacher", "reading", "learner", "candidates"]


def learner_cpu(results: pd.DataFrame) -> str:
    """The column of a run's CPU that the comparison reports: ``learner_cpu_s`` (the learner's
    alone, D-44) where the table has it, else ``cpu_s`` (the whole run's, teacher included)."""
    return "learner_cpu_s" if "learner_cpu_s" in results else "cpu_s"


def table(results: pd.DataFrame, queries=QUERIES) -> pd.DataFrame:
    """Mean and SE of the distance at ``queries`` for every cell, with the runs and the mean CPU
    s per run: one row per cell, columns ``q<k>``, ``q<k>_se``, ``runs``, ``cpu_s`` (the whole
    run's), and ``learner_cpu_s`` (the learner's alone, D-44) where the results have it."""
    rows = []
    for key, part in cells(results).groupby(KEYS, sort=True):
        wide = part.pivot_table(index=PAIR, columns="query", values="distance")
        row = dict(zip(KEYS, key, strict=True))
        for q in queries:
            if q in wide.columns:
                estimate = mean_and_stderr(wide[q].to_numpy())
                row[f"q{q}"], row[f"q{q}_se"] = float(estimate.mean), float(estimate.stderr)
        row["runs"] = len(wide)
        for column in dict.fromkeys(("cpu_s", learner_cpu(part))):  # in order, once
            row[column] = float(part.groupby(PAIR)[column].first().mean())
        rows.append(row)
    return pd.DataFrame(rows)


def markdown(results: pd.DataFrame, queries=QUERIES) -> str:
    """:func:`table` as a Markdown table (mean +/- SE); the CPU column is the learner's where
    the results have it (:func:`learner_cpu`)."""
    frame = table(results, queries)
    column = learner_cpu(results)
    label = "learner CPU s/run" if column == "learner_cpu_s" else "CPU s/run"
    head = "| teacher | reading | learner | candidates | " + " | ".join(
        f"q{q}" for q in queries) + f" | runs | {label} |"
    lines = [head, "|" + "---|" * (len(queries) + 6)]
    for row in frame.itertuples(index=False):
        row = row._asdict()
        values = " | ".join(f"{row[f'q{q}']:.3f} +/- {row[f'q{q}_se']:.3f}"
                            if f"q{q}" in row and not pd.isna(row[f"q{q}"]) else ""
                            for q in queries)
        lines.append(f"| {row['teacher']} | {row['reading']} | {row['learner']} | "
                     f"{row['candidates']} | {values} | {row['runs']} | {row[column]:.1f} |")
    return "\n".join(lines)


def _paired(rows: pd.DataFrame, query: int, first: dict, second: dict):
    """``distance`` of two cells at ``query`` on their common (reward, run) pairs."""
    at = rows[rows["query"] == query]

    def pick(cell):
        mask = np.ones(len(at), dtype=bool)
        for key, value in cell.items():
            mask &= (at[key] == value).to_numpy()
        return at[mask].set_index(PAIR)["distance"]

    a, b = pick(first), pick(second)
    common = a.index.intersection(b.index)
    return a.loc[common], b.loc[common]


def best_reading(rows: pd.DataFrame, teacher: str, learner: str, last: int) -> str | None:
    """The reading of lower mean distance at query ``last`` for this teacher and learner."""
    part = rows[(rows["teacher"] == teacher) & (rows["learner"] == learner)
                & (rows["query"] == last)]
    if learner == "rrc":
        part = part[part["candidates"] == "subset"]
    if part.empty:
        return None
    return str(part.groupby("reading")["distance"].mean().idxmin())


def claim_at_or_below(results: pd.DataFrame, reading: str | None
                      ) -> tuple[bool, str, list[Margin]]:
    """rrc at or below INQUIRE at every query of :data:`QUERIES` under every teacher, each with
    its best reading (``reading`` None) or both with ``reading``."""
    rows = cells(results)
    last = max(QUERIES)
    texts, passed, tested, estimates = [], True, 0, []
    for teacher in sorted(rows["teacher"].unique()):
        readings = {learner: reading or best_reading(rows, teacher, learner, last)
                    for learner in ("rrc", "INQUIRE")}
        if None in readings.values():
            texts.append(f"{teacher}: a learner not run to query {last}")
            passed = False
            continue
        parts, paired_runs = [], 0
        for q in QUERIES:
            ours, theirs = _paired(rows, q, {"teacher": teacher, "learner": "rrc",
                                             "reading": readings["rrc"],
                                             "candidates": "subset"},
                                   {"teacher": teacher, "learner": "INQUIRE",
                                    "reading": readings["INQUIRE"]})
            paired_runs = max(paired_runs, len(ours))  # the queries a short run never reached
            if len(ours) < 2:
                parts.append(f"q{q} fewer than 2 paired runs")
                passed = False
                continue
            difference = paired_difference(ours.to_numpy(), theirs.to_numpy())
            holds = bool(difference.mean <= NOISE_STDERRS * difference.stderr + 1e-12)
            passed &= holds
            tested += 1
            estimates.append(difference)
            parts.append(f"q{q} {ours.mean():.3f} vs {theirs.mean():.3f} "
                         f"({float(difference.mean):+.3f} +/- {float(difference.stderr):.3f}"
                         f"{'' if holds else ', fails'})")
        texts.append(f"{teacher} (rrc {readings['rrc']}, INQUIRE {readings['INQUIRE']}, "
                     f"{paired_runs} runs): " + "; ".join(parts))
    return (*verdict(passed and tested > 0, "; ".join(texts), *estimates),
            [m for difference in estimates for m in margins_of(difference)])


def claim_cpu(results: pd.DataFrame) -> tuple[bool, str]:
    """rrc's CPU per run at most 1/10 of INQUIRE's on the same full candidates; the subset's
    ratio beside it. The learner's CPU alone where the results have it (:func:`learner_cpu`:
    the query draws, the teacher's answers and the evaluations left out, D-44)."""
    rows = cells(results)
    column = learner_cpu(results)
    runs = rows.groupby([*KEYS, *PAIR])[column].first().reset_index(name="cpu_s")
    inquire = runs[runs["learner"] == "INQUIRE"]
    texts, passed = [], None
    for candidates in ("full", "subset"):
        ours = runs[(runs["learner"] == "rrc") & (runs["candidates"] == candidates)]
        if ours.empty or inquire.empty:
            texts.append(f"rrc on the {candidates} set not run")
            continue
        common = ours.merge(inquire, on=["teacher", "reading", *PAIR], suffixes=("", "_i"))
        if common.empty:
            texts.append(f"rrc on the {candidates} set has no run beside INQUIRE's")
            continue
        ratio = common["cpu_s"].mean() / common["cpu_s_i"].mean()
        if candidates == "full":
            passed = bool(ratio <= 0.1)
        what = "learner CPU s" if column == "learner_cpu_s" else "CPU s (teacher included)"
        texts.append(f"rrc all kinds on the {candidates} set {common['cpu_s'].mean():.1f} {what} "
                     f"per run against INQUIRE no-demos (full set) "
                     f"{common['cpu_s_i'].mean():.1f}: ratio {ratio:.3f} over {len(common)} "
                     "runs")
    return verdict(bool(passed), "; ".join(texts))


def claims(tables: dict[str, pd.DataFrame], figure: str = FIGURE) -> list[Claim]:
    """D-37's claims, fixed before the comparison run, as the claims of ``figure``."""
    results = tables["results"]
    return [
        Claim.check(figure, "issue 30: under every teacher, rrc all kinds (its best reading) is "
                    "at or below INQUIRE's learner (its best reading) at queries 1, 5, 10 and 20, "
                    "within 2 SE of the paired difference",
                    lambda: claim_at_or_below(results, None)),
        Claim.check(figure, "issue 30: under every teacher, with INQUIRE's reading (pairwise) "
                    "for both, rrc all kinds is at or below INQUIRE's learner at queries 1, 5, "
                    "10 and 20, within 2 SE of the paired difference",
                    lambda: claim_at_or_below(results, "pairwise")),
        Claim.check(figure, "issue 30: rrc all kinds on INQUIRE's full candidate set takes at "
                    "most 1/10 of INQUIRE's learner's CPU time per run",
                    lambda: claim_cpu(results)),
    ]


def plot(tables: dict[str, pd.DataFrame], figure: str = FIGURE) -> dict:
    """The image ``figure``: one panel per teacher, the distance against queries, a line per
    (learner, reading) (rrc on its subset); the domain in the title when the table has a
    ``domain`` column (``linear_dynamical_system``)."""
    from pipelines.plots.style import mean_and_band, new_figure

    rows = cells(tables["results"])
    rows = rows[(rows["learner"] == "INQUIRE") | (rows["candidates"] == "subset")]
    teachers = sorted(rows["teacher"].unique())
    fig, axes = new_figure(1, len(teachers), panel_size=(4.2, 3.2), squeeze=False)
    colours = {("rrc", "sample"): "C0", ("rrc", "pairwise"): "C1",
               ("INQUIRE", "sample"): "C2", ("INQUIRE", "pairwise"): "C3"}
    for ax, teacher in zip(axes[0], teachers, strict=True):
        part = rows[rows["teacher"] == teacher]
        for (learner, reading), colour in colours.items():
            cell = part[(part["learner"] == learner) & (part["reading"] == reading)]
            if cell.empty:
                continue
            wide = cell.pivot_table(index=PAIR, columns="query", values="distance")
            estimate = mean_and_stderr(wide.to_numpy())
            mean_and_band(ax, wide.columns.to_numpy(), estimate.mean, estimate.stderr, colour,
                          f"{learner}, {reading} reading ({len(wide)} runs)")
        ax.set(title=f"teacher: {teacher}", xlabel="queries",
               ylabel="distance to w* (arccos / pi)")
        ax.legend(frameon=False, fontsize="x-small")
    if "domain" in tables["results"]:  # linear_combo's table has none, and its image no title
        fig.suptitle(f"domain: {tables['results']['domain'].iloc[0]}")
    return {figure: fig}
