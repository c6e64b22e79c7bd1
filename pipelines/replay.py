"""``python -m pipelines.replay <session folder>``: a study session rebuilt from its files alone.

Reads ``session.json`` and ``feedback.jsonl`` (every record validated, :func:`rrc.io.read_feedback`;
a bad one is one line ``error: <file>:<line>: <member>: ...``, exit 2), plans the study's world
from the config the session ran with, replays every answer into the belief (Eq. 6, exactly as
the live session did: the same prior, the same seeded generator for particles), and writes into
``<session folder>/replay/``:

- ``learning_curve.csv``: a row per answer (row 0: the prior) with the kind, answer, score,
  response time, the posterior's entropy and the regret of the robot's plan (where a true reward
  is known; :mod:`pipelines.study.tables`);
- ``learning_curve.png`` (and ``.pdf``): entropy and regret against the number of answers;
- ``posterior.npz``: ``rewards[reward, feature]`` and ``probabilities[reward]`` of the final
  belief (``numpy.load(..., allow_pickle=False)``);
- ``plan.json``: the robot's plan in every query set under the final belief (the cells it visits).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from pipelines.framework import write_csv_atomic, write_text_atomic
from pipelines.study.learner import (
    FEEDBACK_FILE,
    StudyFileError,
    build_learner,
    file_kind,
    read_session,
    refused_as_study_error,
    warn_dropped,
)
from pipelines.study.tables import replayed
from rrc.io import atomic_path


def plot_curve(table):
    """Entropy (and regret, where known) against the number of answers: ``(fig, axes)``."""
    from pipelines.plots.style import new_figure

    fig, axes = new_figure(1, 2, panel_size=(3.6, 2.6))
    for ax, metric, label in ((axes[0], "entropy", "posterior entropy (nats)"),
                              (axes[1], "regret", "regret of the robot's plan")):
        values = table[metric].to_numpy(float)
        if np.isfinite(values).any():
            ax.plot(table["answered"], values, marker="o", color="C0" if metric == "entropy"
                    else "C3")
        else:
            ax.text(0.5, 0.5, "no true reward known", ha="center", va="center",
                    transform=ax.transAxes)
        ax.set_xlabel("answers")
        ax.set_ylabel(label)
    fig.suptitle(f"participant {table['participant'].iloc[0]}")
    return fig, axes


def replay(folder: str | Path) -> dict:
    """Replay the session in ``folder``; write ``replay/`` (module docstring) and return
    ``{"table", "posterior" (the final belief), "plans", "out"}``."""
    folder = Path(folder)
    if not folder.is_dir():
        raise StudyFileError(f"{folder}: {file_kind(folder) or 'missing'}; allowed: a session "
                             f"folder (session.json and {FEEDBACK_FILE})")
    stored = read_session(folder)
    warn_dropped(stored)
    out = folder / "replay"
    if (out.exists() or out.is_symlink()) and not out.is_dir():
        raise StudyFileError(f"{out}: not a folder ({file_kind(out) or 'a file'}); allowed: a "
                             "folder for the replay's files (or nothing there: it is created)")
    learner = build_learner(stored.config)
    beliefs, table = replayed(learner, stored)
    posterior = beliefs[-1]
    plans = [{"query_set": index, "grid": learner.world.grid(index)["name"],
              "cells": learner.world.plan(index, posterior)}
             for index in range(len(learner.world.query_sets))]
    with refused_as_study_error():
        out.mkdir(exist_ok=True)
        write_csv_atomic(table, out / "learning_curve.csv")
        with atomic_path(out / "posterior.npz") as temporary, temporary.open("wb") as handle:
            np.savez(handle, rewards=posterior.rewards, probabilities=posterior.probabilities)
        write_text_atomic(json.dumps(plans, indent=1) + "\n", out / "plan.json")
        from pipelines.plots.style import save_figure

        fig, _ = plot_curve(table)
        save_figure(fig, out / "learning_curve")
    return {"table": table, "posterior": posterior, "plans": plans, "out": out}


def main(arguments: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m pipelines.replay", description=__doc__
                                     .split("\n\n")[0])
    parser.add_argument("session", help="a session folder (session.json, feedback.jsonl)")
    folder = parser.parse_args(arguments).session
    try:
        result = replay(folder)
    except StudyFileError as error:
        print(f"error: {error}", file=sys.stderr, flush=True)
        raise SystemExit(2) from None
    table, last = result["table"], result["table"].iloc[-1]
    regret = "" if np.isnan(last["regret"]) else f", regret {last['regret']:.4g}"
    print(f"replayed {len(table) - 1} answers of {last['participant']}: entropy "
          f"{table['entropy'].iloc[0]:.4g} -> {last['entropy']:.4g}{regret}")
    for plan in result["plans"]:  # a walk's cells, or (the flight world) the option chosen
        cells = plan["cells"]
        shown = f"{len(cells) - 1} moves" if isinstance(cells, list) else f"option {cells + 1}"
        print(f"plan in {plan['grid']}: {shown}")
    print(f"written: {result['out']}")


if __name__ == "__main__":
    main()
