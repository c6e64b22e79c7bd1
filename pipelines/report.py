"""The report: every reproduced figure beside the paper's claims, each checked on the data.

``python -m pipelines.report [--outputs DIR]`` rebuilds ``<outputs>/report/index.html`` from
``<outputs>/figures/*.png`` and ``<outputs>/report/claims.csv``. Figures appear in the paper's
order (appendix_a, fig2, fig3, fig4, fig4_soft, fig5, fig6, fig6_adaptive), others after, and
the versions of the libraries that drew them (the environment the report is built in: ``make
reproduce`` draws and reports in the venv of ``requirements.lock``).
"""

from __future__ import annotations

import argparse
import html
import os
import sys
from pathlib import Path

import pandas as pd

VERSIONED = ("numpy", "scipy", "pandas", "matplotlib", "joblib", "hydra-core")

FIGURE_ORDER = ["appendix_a", "fig2", "fig3", "fig4", "fig4_soft", "fig5", "fig6", "fig6_adaptive"]

_STYLE = """
body { font-family: sans-serif; margin: 2em; max-width: 110em; }
section { display: flex; gap: 2em; align-items: flex-start; margin-bottom: 3em; }
section > a { flex: 0 0 60%; }
section img { width: 100%; border: 1px solid #ddd; }
table { border-collapse: collapse; }
td, th { border: 1px solid #ccc; padding: 0.3em 0.6em; vertical-align: top; text-align: left; }
.passed { color: #1a7f37; font-weight: bold; }
.failed { color: #cf222e; font-weight: bold; }
"""


def figure_order(names) -> list[str]:
    """The paper's figures first, in the paper's order, then any others alphabetically."""
    names = set(names)
    known = [name for name in FIGURE_ORDER if name in names]
    return known + sorted(names - set(FIGURE_ORDER))


def _claims_table(claims: pd.DataFrame) -> str:
    if claims.empty:
        return "<p>No claims checked for this figure.</p>"
    rows = []
    for claim in claims.itertuples(index=False):
        passed = str(claim.passed).lower() == "true"
        verdict = '<span class="passed">passed</span>' if passed else (
            '<span class="failed">failed</span>'
        )
        rows.append(
            f"<tr><td>{verdict}</td><td>{html.escape(str(claim.claim))}</td>"
            f"<td>{html.escape(str(claim.evidence))}</td></tr>"
        )
    header = "<tr><th>check</th><th>claim</th><th>evidence</th></tr>"
    return f"<table>{header}{''.join(rows)}</table>"


def _section(name: str, claims: pd.DataFrame, has_image: bool) -> str:
    quoted = html.escape(name)
    image = (
        f'<a href="../figures/{quoted}.pdf"><img src="../figures/{quoted}.png" alt="{quoted}"></a>'
        if has_image
        else "<p>(no figure image)</p>"
    )
    return f"<h2>{quoted}</h2>\n<section>{image}<div>{_claims_table(claims)}</div></section>"


def package_versions(packages=VERSIONED) -> dict[str, str]:
    """The installed version of each of ``packages`` ("not installed" when missing)."""
    from importlib import metadata

    versions = {}
    for package in packages:
        try:
            versions[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            versions[package] = "not installed"
    return versions


def _versions_html(versions: dict[str, str]) -> str:
    listed = ", ".join(f"{html.escape(name)} {html.escape(version)}"
                       for name, version in versions.items())
    return f'<p class="versions">Drawn with {listed}.</p>\n'


def render_report(figures: list[str], claims: pd.DataFrame) -> str:
    """The HTML of the report for figure images ``figures`` (names) and the claims table."""
    names = figure_order(set(figures) | set(claims["figure"].astype(str)))
    passed = int((claims["passed"].astype(str).str.lower() == "true").sum())
    summary = f"<p>{passed} of {len(claims)} claims passed.</p>"
    sections = [
        _section(name, claims[claims["figure"].astype(str) == name], name in figures)
        for name in names
    ]
    return (
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\">"
        "<title>rrc: reproduced figures and checked claims</title>"
        f"<style>{_STYLE}</style></head><body>\n"
        "<h1>Reward-rational (implicit) choice: reproduced figures and checked claims</h1>\n"
        f"{summary}\n" + _versions_html(package_versions()) + "\n".join(sections)
        + "\n</body></html>\n"
    )


def build_report(outputs: str | os.PathLike) -> Path:
    """Rebuild ``<outputs>/report/index.html``; returns its path."""
    from pipelines._outputs import CLAIM_COLUMNS, write_text_atomic
    from pipelines._tasks import read_csv

    outputs = Path(outputs)
    claims_path = outputs / "report" / "claims.csv"
    claims = read_csv(claims_path) if claims_path.exists() else pd.DataFrame(columns=CLAIM_COLUMNS)
    figures = sorted(path.stem for path in (outputs / "figures").glob("*.png"))
    return write_text_atomic(render_report(figures, claims), outputs / "report" / "index.html")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--outputs", default="outputs", help="outputs folder (default: outputs)")
    args = parser.parse_args(argv)
    if not Path(args.outputs).is_dir():
        print(f"error: --outputs: {args.outputs}: no such folder; allowed: the paths.outputs "
              "folder of earlier runs", file=sys.stderr)
        return 2
    print(build_report(args.outputs))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
