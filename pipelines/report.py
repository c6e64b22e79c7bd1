"""The report: every reproduced figure beside the paper's claims, each checked on the data.

``python -m pipelines.report [--outputs DIR]`` rebuilds ``<outputs>/report/index.html`` from
``<outputs>/figures/*.png`` and ``<outputs>/report/claims.csv``. Figures appear in the paper's
order (the ``reproduce`` group of the figure registry, each figure followed by its other images,
such as fig4_soft: :func:`pipelines.framework.registry.report_order`), others after. Beside
each claim: its pass rate over the variants of ``make robustness``
(``<outputs>/report/robustness.csv``, when present). Under each figure: its provenance, from
``<outputs>/results/<FIGURE>/provenance.json`` (``record_provenance``, written by every run and
by the aggregator): the git commit, the config it ran with (copied to
``<outputs>/report/configs/``) and its wall time. At the top: the versions of the libraries that
drew the figures (the environment the report is built in: ``make reproduce`` draws and
reports in the venv of ``requirements.lock``).
"""

from __future__ import annotations

import argparse
import html
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

from pipelines.framework import lazy, read_csv, write_text_atomic
from pipelines.framework.files import refused_writes_exit
from pipelines.framework.pass_rates import pass_rates
from pipelines.framework.registry import owner, report_order
from rrc.io import atomic_path

pd = lazy("pandas")

VERSIONED = ("numpy", "scipy", "pandas", "matplotlib", "joblib", "hydra-core")
CLAIM_COLUMNS = ["figure", "claim", "passed", "evidence"]
"""The columns of ``<outputs>/report/claims.csv``: one row per claim checked on the data."""

PROVENANCE_FILE = "provenance.json"
_REPOSITORY = Path(__file__).resolve().parent.parent


def git_commit() -> str:
    """The commit of the code, with ``+changes`` when tracked files differ from it; ``unknown``
    outside a git checkout."""
    def git(*arguments):
        return subprocess.run(["git", *arguments], cwd=_REPOSITORY, capture_output=True,
                              text=True, timeout=10, check=True).stdout.strip()
    try:
        commit = git("rev-parse", "--short=12", "HEAD")
        changed = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return commit + ("+changes" if changed else "")


def record_provenance(folder: str | os.PathLike, configs, started: float,
                      commit: str | None = None) -> Path:
    """Write ``<folder>/provenance.json``: commit, config files, wall time since ``started``.

    Parameters
    ----------
    folder : path
        ``<outputs>/results/<FIGURE>/`` (or a multirun job's folder).
    configs : list of paths
        The ``.hydra/config.yaml`` of the run, or of every job of a multirun.
    started : float
        ``time.time()`` when the run (or the first job) started.
    commit : str, optional
        ``git_commit()`` when omitted.
    """
    record = {
        "commit": commit or git_commit(),
        "configs": [str(path) for path in configs],
        "started": time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(started)),
        "started_epoch": started,
        "wall_seconds": round(time.time() - started, 1),
    }
    return write_text_atomic(json.dumps(record, indent=2) + "\n", Path(folder) / PROVENANCE_FILE)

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


def _rate(robustness: pd.DataFrame | None, figure: str, claim: str) -> str:
    if robustness is None or robustness.empty:
        return ""
    part = robustness[(robustness["figure"].astype(str) == figure)
                      & (robustness["claim"].astype(str) == claim)]
    if part.empty:
        return "not run"
    rate = pass_rates(part).iloc[0]  # a claim near its threshold: its rate over seeds 0-9
    title = f' title="failing: {html.escape(rate.failing)}"' if rate.failing else ""
    rule = f" (near its threshold; {rate.rated_on})" if rate.near else ""
    verdict = "" if rate.holds else " does not hold"
    return f"<span{title}>{int(rate.passed)}/{int(rate.variants)}</span>{rule}{verdict}"


def _claims_table(claims: pd.DataFrame, robustness: pd.DataFrame | None = None) -> str:
    if claims.empty:
        return "<p>No claims checked for this figure.</p>"
    rows = []
    with_rates = robustness is not None and not robustness.empty
    for claim in claims.itertuples(index=False):
        passed = str(claim.passed).lower() == "true"
        verdict = '<span class="passed">passed</span>' if passed else (
            '<span class="failed">failed</span>'
        )
        rate = (f"<td>{_rate(robustness, str(claim.figure), str(claim.claim))}</td>"
                if with_rates else "")
        rows.append(
            f"<tr><td>{verdict}</td>{rate}<td>{html.escape(str(claim.claim))}</td>"
            f"<td>{html.escape(str(claim.evidence))}</td></tr>"
        )
    rate_header = "<th>robustness (passed / variants)</th>" if with_rates else ""
    header = f"<tr><th>check</th>{rate_header}<th>claim</th><th>evidence</th></tr>"
    return f"<table>{header}{''.join(rows)}</table>"


def _variants_table(robustness: pd.DataFrame | None, figure: str) -> str:
    """Each variant's verdict on each claim of ``figure`` (a collapsed table)."""
    if robustness is None or robustness.empty:
        return ""
    part = robustness[robustness["figure"].astype(str) == figure]
    if part.empty:
        return ""
    claims = list(dict.fromkeys(part["claim"].astype(str)))
    header = "<tr><th>variant</th>" + "".join(
        f'<th title="{html.escape(claim)}">{index + 1}</th>' for index, claim in enumerate(claims)
    ) + "</tr>"
    rows = []
    for variant, runs in part.groupby("variant", sort=False):
        verdicts = dict(zip(runs["claim"].astype(str),
                            runs["passed"].astype(str).str.lower() == "true", strict=True))
        cells = "".join(
            "<td></td>" if claim not in verdicts else
            ('<td class="passed">pass</td>' if verdicts[claim] else '<td class="failed">FAIL</td>')
            for claim in claims)
        rows.append(f"<tr><td>{html.escape(str(variant))}</td>{cells}</tr>")
    legend = "".join(f"<li>{html.escape(claim)}</li>" for claim in claims)
    return (f"<details><summary>robustness by variant ({part['variant'].nunique()} variants)"
            f"</summary><ol>{legend}</ol><table>{header}{''.join(rows)}</table></details>")


def _provenance(record: dict | None) -> str:
    if not record:
        return ""
    links = ", ".join(f'<a href="{html.escape(link)}">{html.escape(Path(link).name)}</a>'
                      for link in record.get("config_links", []))
    return (f"<p>Provenance: commit <code>{html.escape(str(record.get('commit')))}</code>; "
            f"started {html.escape(str(record.get('started')))}, wall time "
            f"{record.get('wall_seconds')} s; config: {links or '(not found)'}.</p>")


def _section(name: str, claims: pd.DataFrame, has_image: bool,
             robustness: pd.DataFrame | None = None, provenance: dict | None = None) -> str:
    quoted = html.escape(name)
    image = (
        f'<a href="../figures/{quoted}.pdf"><img src="../figures/{quoted}.png" alt="{quoted}"></a>'
        if has_image
        else "<p>(no figure image)</p>"
    )
    return (f"<h2>{quoted}</h2>\n{_provenance(provenance)}\n<section>{image}"
            f"<div>{_claims_table(claims, robustness)}{_variants_table(robustness, name)}</div>"
            "</section>")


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


def render_report(figures: list[str], claims: pd.DataFrame,
                  robustness: pd.DataFrame | None = None,
                  provenance: dict[str, dict] | None = None) -> str:
    """The HTML of the report for figure images ``figures`` (names) and the claims table, with
    the pass rates of ``robustness`` (rows figure, claim, variant, passed) and each figure's
    ``provenance`` (``load_provenance``) when given."""
    names = report_order(set(figures) | set(claims["figure"].astype(str)))
    passed = int((claims["passed"].astype(str).str.lower() == "true").sum())
    summary = f"<p>{passed} of {len(claims)} claims passed.</p>"
    if robustness is not None and not robustness.empty:
        summary += (f"<p>Robustness: each claim re-checked on {robustness['variant'].nunique()} "
                    "variants (other seeds and settings, <code>make robustness</code>); the "
                    "failing variants show on hovering over a rate.</p>")
    provenance = provenance or {}
    sections = [
        _section(name, claims[claims["figure"].astype(str) == name], name in figures,
                 robustness, provenance.get(name, provenance.get(owner(name))))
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
    outputs = Path(outputs)
    claims_path = outputs / "report" / "claims.csv"
    claims = read_csv(claims_path) if claims_path.exists() else pd.DataFrame(columns=CLAIM_COLUMNS)
    figures = sorted(path.stem for path in (outputs / "figures").glob("*.png"))
    robustness_path = outputs / "report" / "robustness.csv"
    robustness = read_csv(robustness_path) if robustness_path.exists() else None
    html_text = render_report(figures, claims, robustness, load_provenance(outputs))
    return write_text_atomic(html_text, outputs / "report" / "index.html")


def load_provenance(outputs: str | os.PathLike) -> dict[str, dict]:
    """Each figure's ``provenance.json``, its configs copied to ``<outputs>/report/configs/``
    (``config_links``, relative to the report) so the report keeps them when runs are removed."""
    outputs = Path(outputs)
    records = {}
    for path in sorted((outputs / "results").glob(f"*/{PROVENANCE_FILE}")):
        try:
            record = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        figure, links = path.parent.name, []
        for index, config in enumerate(record.get("configs", [])):
            source = Path(config)
            suffix = f"-{index}" if len(record["configs"]) > 1 else ""
            target = outputs / "report" / "configs" / f"{figure}{suffix}.yaml"
            if source.exists():
                target.parent.mkdir(parents=True, exist_ok=True)
                if not target.exists() or source.read_bytes() != target.read_bytes():
                    with atomic_path(target) as temporary:  # never a half-copied config
                        shutil.copyfile(source, temporary)
            if target.exists():
                links.append(f"configs/{target.name}")
        records[figure] = {**record, "config_links": links}
    return records


def outputs_folder_error(outputs: str | os.PathLike) -> str:
    """The one-line error for an ``--outputs`` that is not a folder; "" when it is one."""
    if Path(outputs).is_dir():
        return ""
    return (f"error: --outputs: {outputs}: no such folder; allowed: the paths.outputs folder of "
            "earlier runs")


@refused_writes_exit()  # a read-only or full outputs folder: one line, exit 2
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--outputs", default="outputs", help="outputs folder (default: outputs)")
    args = parser.parse_args(argv)
    if error := outputs_folder_error(args.outputs):
        print(error, file=sys.stderr)
        return 2
    print(build_report(args.outputs))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
