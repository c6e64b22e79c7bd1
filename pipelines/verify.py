"""Re-check every claim from the saved results; exit 1 if one fails or nothing was saved.

``python -m pipelines.verify [--outputs DIR]`` reads each ``<outputs>/results/<FIGURE>/``
(its tables and the ``pipeline.json`` naming the module that made them), calls that module's
``claims(tables)``, rewrites the rows of those figures in ``<outputs>/report/claims.csv``,
rebuilds the report and prints one line per claim. ``--known-failure 'FIGURE: CLAIM'`` names a
claim of the paper that this implementation checks and finds not to hold (documented in
docs/DECISIONS.md): it is still printed as a failure, but only other failures change the exit
code (``make reproduce`` uses it; ``make verify`` does not). ``--group reproduce`` (a group of
the figure registry, :mod:`pipelines.framework.registry`) expects each of its figures to have
saved results: a missing one is a failed check. An ``--outputs`` that is not a folder is one
line ``error: --outputs: ...`` and exit code 2.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from pathlib import Path

from pipelines.framework import Claim, registry
from pipelines.framework.files import refused_writes_exit
from pipelines.framework.outputs import PIPELINE_FILE, collect_claims, load_results, merge_claims
from pipelines.report import PROVENANCE_FILE, outputs_folder_error


def _check_folder(folder: Path) -> list[Claim]:
    if not (folder / PROVENANCE_FILE).is_file():  # written with the tables by every run
        return [Claim(folder.name, "the saved results are complete", False,
                      f"{folder / PROVENANCE_FILE}: missing; the run that wrote these tables "
                      "did not finish writing them (a full disk?): rerun it")]
    try:
        module_name, tables = load_results(folder)
        # saved results name the code that checks them: only a pipeline module may be imported
        if not module_name.startswith("pipelines."):
            raise ValueError(f"{PIPELINE_FILE} names {module_name!r}; allowed: pipelines.<name>")
        module = importlib.import_module(module_name)
    except Exception as error:  # noqa: BLE001 - an unreadable result is a failed check
        return [Claim(folder.name, "the saved results could be read", False, repr(error))]
    return collect_claims(module, tables)


def verify(outputs: str | os.PathLike) -> list[Claim]:
    """Re-check the claims of every saved figure, update claims.csv and the report."""
    outputs = Path(outputs)
    claims: list[Claim] = []
    for description in sorted((outputs / "results").glob(f"*/{PIPELINE_FILE}")):
        folder_claims = _check_folder(description.parent)
        replaced = {claim.figure for claim in folder_claims} | {description.parent.name}
        # The report is rebuilt under the claims lock, so a pipeline finishing meanwhile never
        # has its newer report overwritten by one built from older claims.
        merge_claims(folder_claims, outputs, replaced, rebuild_report=True)
        claims += folder_claims
    return claims


def missing_figures(outputs: str | os.PathLike, groups: list[str]) -> list[Claim]:
    """A failed check for each figure of ``groups`` that has no saved results in ``outputs``."""
    return [Claim(entry.name, "the figure's results were saved", False,
                  f"{Path(outputs) / 'results' / entry.name / PIPELINE_FILE}: missing; run "
                  f"it (python -m pipelines.run_steps --figure {entry.name})")
            for name in groups for entry in registry.group(name)
            if not (Path(outputs) / "results" / entry.name / PIPELINE_FILE).is_file()]


def _is_known(claim: Claim, known_failures: list[str]) -> bool:
    return any(f"{claim.figure}: {claim.claim}".startswith(known) for known in known_failures)


@refused_writes_exit()  # a read-only or full outputs folder: one line, exit 2
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--outputs", default="outputs", help="outputs folder (default: outputs)")
    parser.add_argument(
        "--known-failure", action="append", default=[], metavar="'FIGURE: CLAIM'",
        help="a claim known not to reproduce (matched as a prefix of 'figure: claim'): it is "
             "still checked and printed as FAIL, but does not make the exit code non-zero",
    )
    parser.add_argument(
        "--group", action="append", default=[], choices=registry.GROUPS,
        help="a group of the figure registry whose every figure must have saved results",
    )
    args = parser.parse_args(argv)
    if error := outputs_folder_error(args.outputs):  # a wrong path, not a failed claim: exit 2
        print(error, file=sys.stderr)
        return 2
    claims = verify(args.outputs) + missing_figures(args.outputs, args.group)
    if not claims:
        print(f"error: no saved results under {Path(args.outputs) / 'results'}", file=sys.stderr)
        return 1
    for claim in claims:
        verdict = "PASS" if claim.passed else "FAIL"
        if not claim.passed and _is_known(claim, args.known_failure):
            verdict = "FAIL (known)"
        print(f"{verdict}  {claim.figure}: {claim.claim} -- {claim.evidence}")
    failed = [claim for claim in claims if not claim.passed]
    unexpected = [claim for claim in failed if not _is_known(claim, args.known_failure)]
    print(f"{len(claims) - len(failed)} of {len(claims)} claims passed"
          + (f"; {len(failed) - len(unexpected)} known failure(s)" if failed else ""))
    return 1 if unexpected else 0


if __name__ == "__main__":
    raise SystemExit(main())
