"""Run several pipeline steps in one Python process: ``python -m pipelines.run_steps STEP ...``.

Each STEP is one command line of a ``pipelines`` module without the ``python -m pipelines.``
prefix, quoted as one argument, e.g.::

    python -m pipelines.run_steps "fig3" "fig4 n_jobs=2" \\
        "fig6 -m human.beta0_star=0,5 hydra/launcher=joblib" \\
        "aggregate outputs/multiruns/fig6/make --pipeline fig6"

It runs exactly what ``python -m pipelines.<STEP>`` runs (a Hydra entry point, with its
overrides and multiruns, or a plain ``main(argv)`` such as ``aggregate`` and ``verify``), in
order, and stops at the first step that fails, with its exit code. What it saves is start-up:
numpy, scipy, pandas, matplotlib and Hydra are imported once, and joblib's worker processes
start once and serve every step.

``python -m pipelines.run_steps --group reproduce [--group beyond] [--n-jobs N]`` runs the
steps of every figure of those groups of the figure registry
(:mod:`pipelines.framework.registry`), each figure's multirun folder emptied first, then
``pipelines.verify`` with the figures' known failures; ``make reproduce``, ``make beyond`` and
``make all`` run this. ``--figure NAME`` runs one figure's steps (``make fig4``); each
``--override KEY=VALUE`` is added to the registered steps that run a figure's own module
(``--figure fig4 --override experiment=fig4_smoke``).
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import shlex
import shutil
import sys
import time

from pipelines.framework import registry
from pipelines.framework.outputs import figures_in_background
from pipelines.framework.signals import interruptible
from pipelines.framework.workers import workers_die_with_parent


def _exit_code(value) -> int:
    if value is None:
        return 0
    if isinstance(value, int):
        return value
    print(f"error: {value}", file=sys.stderr)
    return 1


def run_step(step: str) -> int:
    """Run one step (``"<module> [arguments ...]"``) in this process; its exit code."""
    words = shlex.split(step)
    if not words:
        print("error: an empty step; allowed: '<pipelines module> [arguments ...]'",
              file=sys.stderr)
        return 2
    name, arguments = words[0].removeprefix("pipelines."), words[1:]
    try:
        module = importlib.import_module(f"pipelines.{name}")
    except ModuleNotFoundError as error:
        print(f"error: step {step!r}: no module pipelines.{name} ({error})", file=sys.stderr)
        return 2
    main = getattr(module, "main", None)
    if not callable(main):
        print(f"error: step {step!r}: pipelines.{name} has no main()", file=sys.stderr)
        return 2
    saved = sys.argv
    sys.argv = [f"pipelines.{name}", *arguments]
    try:
        # Hydra entry points read sys.argv; the plain ones take argv.
        takes_argv = "argv" in inspect.signature(main).parameters
        result = main(arguments) if takes_argv else main()
        return _exit_code(result if takes_argv else None)
    except SystemExit as stop:
        return _exit_code(stop.code)
    finally:
        sys.argv = saved


def _chosen(groups: list[str], names: list[str]) -> list[registry.Figure]:
    """The registered figures of ``groups``, then the figures ``names``."""
    return ([entry for name in groups for entry in registry.group(name)]
            + [registry.figure(name) for name in names])


def registered_steps(groups: list[str], names: list[str], n_jobs: int,
                     overrides: list[str] = ()) -> list[str]:
    """The steps of the registered figures of ``groups`` (then ``pipelines.verify`` of those
    groups with every figure's known failures) and of the figures ``names``; ``overrides``
    are added to each step that runs a figure's own module (not to its aggregation)."""
    steps = [shlex.join([*shlex.split(step), *overrides])
             if shlex.split(step)[0] == entry.module.removeprefix("pipelines.") else step
             for entry in _chosen(groups, names) for step in entry.commands(n_jobs)]
    if groups:
        known = [prefix for entry in registry.figures()
                 for prefix in entry.known_failure_prefixes()]
        steps.append(shlex.join(["verify", *[f"--group={name}" for name in groups],
                                 *[f"--known-failure={prefix}" for prefix in known]]))
    return steps


def empty_sweeps(groups: list[str], names: list[str]) -> None:
    """Remove the multirun folders of the registered figures whose steps sweep into one
    (``{sweep}``), so that each aggregate holds only the jobs of this run."""
    for entry in _chosen(groups, names):
        if any("{sweep}" in step for step in entry.steps):
            shutil.rmtree(entry.sweep, ignore_errors=True)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("steps", nargs="*", help="'<pipelines module> [arguments ...]'")
    parser.add_argument("--group", action="append", default=[], choices=registry.GROUPS,
                        help="the registered figures of a make group, then verify")
    parser.add_argument("--figure", action="append", default=[], metavar="NAME",
                        help="one registered figure's steps")
    parser.add_argument("--n-jobs", type=int, default=2, metavar="N",
                        help="joblib workers (or launcher jobs) of a registered figure's steps")
    parser.add_argument("--override", action="append", default=[], metavar="KEY=VALUE",
                        help="added to a registered figure's steps (e.g. experiment=fig4_smoke)")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(sys.argv[1:] if argv is None else argv)
    try:
        steps = [*registered_steps(args.group, args.figure, args.n_jobs, args.override),
                 *args.steps]
    except ValueError as error:  # an unknown figure
        print(f"error: --{error}", file=sys.stderr)
        return 2
    if not steps:
        print("error: no steps; allowed: one or more '<pipelines module> [arguments ...]', "
              "--group or --figure", file=sys.stderr)
        return 2
    empty_sweeps(args.group, args.figure)
    started = time.perf_counter()
    # SIGTERM ends the steps as Ctrl-C does, the joblib workers they share included; each
    # figure is drawn by a child process while the next step computes
    with interruptible(), workers_die_with_parent(), figures_in_background() as figures:
        for step in steps:
            if shlex.split(step)[:1] in ([name] for name in READS_FIGURES):
                figures.finish()
            step_started = time.perf_counter()
            code = run_step(step)
            print(f"[{time.perf_counter() - step_started:.1f} s] {step}", flush=True)
            if code != 0:
                print(f"error: step {step!r} failed (exit code {code}); later steps not run",
                      file=sys.stderr)
                return code
            if code := _drawing_failed(figures):
                return code
        figures.wait()
        if code := _drawing_failed(figures):
            return code
    print(f"[{time.perf_counter() - started:.1f} s] all {len(steps)} steps", flush=True)
    return 0


READS_FIGURES = ("verify", "report", "pipelines.verify", "pipelines.report")
"""The steps that read the saved figures or the report: the figures being drawn are waited for
first, and the reports rebuilt."""


def _drawing_failed(figures) -> int:
    """The exit code of the first child that failed to draw its figures (its error printed),
    else 0."""
    failure = figures.failure()
    if failure is None:
        return 0
    what, code = failure
    print(f"error: drawing {what} failed (exit code {code}); later steps not run",
          file=sys.stderr)
    return code


if __name__ == "__main__":
    raise SystemExit(main())
