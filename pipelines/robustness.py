"""Every claim under other seeds and settings: pass rates from the jobs of Hydra multiruns.

``python -m pipelines.robustness <root> [--outputs DIR]`` reads every multirun folder under
``<root>`` (``make robustness`` writes one per figure and setting, e.g.
``outputs/multiruns/robustness/fig6-count/``), checks each job's claims on that job's own tables
with the module named in its ``pipeline.json`` (exactly as ``pipelines.verify`` checks the saved
results), and writes ``<outputs>/report/robustness.csv`` (figure, claim, variant, passed,
evidence, and the claim's margin nearest its threshold, ``margin_estimate``, ``margin_stderr``,
``margin_threshold``, empty for a claim that compares no estimate with a standard error; the
variant is the job's overrides) and rebuilds the report, whose claims tables then
give each claim's pass rate over the variants. Prints one line per claim: passed / variants.

Pass rates that do not flatter (issue 30): a claim whose evidence lies within its own standard
error of its threshold at some variant (:func:`margin`, :func:`is_near`) sits on its boundary,
and three seeds say little about it. Such a claim is rerun at seeds 0-9 (``make robustness``'s
sweeps whose folder ends in ``-seeds10``), and its pass rate is the one over those runs; a claim
that holds at fewer than half of the runs it is rated on is said not to hold
(:func:`pipelines.framework.pass_rates.pass_rates`, the rule's module, which the report reads too).
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import sys
from pathlib import Path

import pandas as pd

from pipelines.aggregate import job_folders, job_overrides
from pipelines.framework import read_csv, write_csv_atomic
from pipelines.framework.files import refused_writes_exit
from pipelines.framework.outputs import PIPELINE_FILE, collect_claims
from pipelines.framework.pass_rates import (  # noqa: F401 - the rule's public names, here too
    HOLDS_SHARE,
    MARGIN_COLUMNS,
    NEAR_STDERRS,
    WIDE_SWEEP,
    Margin,
    is_near,
    is_wide,
    margin,
    nearest,
    pass_rates,
)
from pipelines.report import build_report

ROBUSTNESS_COLUMNS = ["figure", "claim", "variant", "passed", "evidence", *MARGIN_COLUMNS]
# Overrides that change where or how a job runs, not what it computes.
_NOT_A_SETTING = ("hydra", "n_jobs", "paths", "progress")


def variant_name(overrides: dict) -> str:
    """``"seed=2 reward_space.n=50"``: the job's overrides that change what it computes."""
    kept = {key: value for key, value in overrides.items()
            if not any(key == name or key.startswith(f"{name}.") or key.startswith(f"{name}/")
                       for name in _NOT_A_SETTING)}
    return " ".join(f"{key}={value}" for key, value in sorted(kept.items())) or "defaults"


def job_claims(folder: Path) -> pd.DataFrame:
    """The claims of one multirun job, checked on its own tables."""
    description = json.loads((folder / PIPELINE_FILE).read_text(encoding="utf-8"))
    name = description["module"]
    if not name.startswith("pipelines."):
        raise ValueError(f"{folder / PIPELINE_FILE} names {name!r}; allowed: pipelines.<name>")
    module = importlib.import_module(name)
    tables = {path.stem: read_csv(path) for path in sorted(folder.glob("*.csv"))}
    variant = f"{folder.parent.name}: {variant_name(job_overrides(folder))}"
    rows = []
    for claim in collect_claims(module, tables):
        found = nearest(claim.margins)  # the point of the claim nearest its threshold
        values = (found.estimate, found.stderr, found.threshold) if found else (math.nan,) * 3
        rows.append({"figure": claim.figure, "claim": claim.claim, "variant": variant,
                     "passed": bool(claim.passed), "evidence": claim.evidence,
                     **dict(zip(MARGIN_COLUMNS, values, strict=True))})
    return pd.DataFrame(rows, columns=ROBUSTNESS_COLUMNS)


def sweep_folders(root: str | os.PathLike) -> list[Path]:
    """The multirun folders under ``root`` (those holding ``multirun.yaml``), sorted."""
    root = Path(root)
    candidates = [root, *sorted(path for path in root.iterdir() if path.is_dir())]
    return [path for path in candidates if (path / "multirun.yaml").exists()]


def collect(root: str | os.PathLike) -> pd.DataFrame:
    """Every job's claims under ``root``, one row per (claim, variant)."""
    frames = []
    for sweep in sweep_folders(root):
        for folder in job_folders(sweep):
            if (folder / PIPELINE_FILE).exists():  # a job that failed wrote no description
                frames.append(job_claims(folder))
    if not frames:
        raise FileNotFoundError(f"{root}: no multirun jobs with {PIPELINE_FILE}; allowed: the "
                                "folder `make robustness` writes (outputs/multiruns/robustness)")
    return pd.concat(frames, ignore_index=True)


@refused_writes_exit()  # a read-only or full outputs folder: one line, exit 2
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", type=Path, help="folder of the multiruns (make robustness)")
    parser.add_argument("--outputs", default="outputs", help="outputs folder (default: outputs)")
    args = parser.parse_args(argv)
    try:
        if not args.root.is_dir():
            raise FileNotFoundError(f"{args.root}: no such folder; allowed: the folder `make "
                                    "robustness` writes (outputs/multiruns/robustness)")
        robustness = collect(args.root)
    except FileNotFoundError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    path = Path(args.outputs) / "report" / "robustness.csv"
    write_csv_atomic(robustness, path)
    for row in pass_rates(robustness).itertuples(index=False):
        rule = (f" [near its threshold; rated on {row.rated_on}]" if row.near else "") + (
            "" if row.holds else " [does not hold]")
        print(f"{row.passed}/{row.variants}  {row.figure}: {row.claim}{rule}")
    print(f"{path}; report: {build_report(args.outputs)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
