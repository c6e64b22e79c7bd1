"""Re-check every claim from the saved results; exit 1 if one fails or nothing was saved.

``python -m pipelines.verify [--outputs DIR]`` reads each ``<outputs>/results/<FIGURE>/``
(its tables and the ``pipeline.json`` naming the module that made them), calls that module's
``claims(tables)``, rewrites the rows of those figures in ``<outputs>/report/claims.csv``,
rebuilds the report and prints one line per claim.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from pathlib import Path

from pipelines._outputs import PIPELINE_FILE, Claim, collect_claims, load_results, merge_claims
from pipelines.report import build_report


def _check_folder(folder: Path) -> list[Claim]:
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
        merge_claims(folder_claims, outputs, replaced)
        claims += folder_claims
    if claims:
        build_report(outputs)
    return claims


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--outputs", default="outputs", help="outputs folder (default: outputs)")
    args = parser.parse_args(argv)
    claims = verify(args.outputs)
    if not claims:
        print(f"error: no saved results under {Path(args.outputs) / 'results'}", file=sys.stderr)
        return 1
    for claim in claims:
        verdict = "PASS" if claim.passed else "FAIL"
        print(f"{verdict}  {claim.figure}: {claim.claim} -- {claim.evidence}")
    failed = sum(not claim.passed for claim in claims)
    print(f"{len(claims) - failed} of {len(claims)} claims passed")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
