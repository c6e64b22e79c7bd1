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
start once and serve every step. ``make reproduce`` runs its figures this way; a new figure is
one more STEP there.
"""

from __future__ import annotations

import importlib
import inspect
import shlex
import sys
import time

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


def main(argv: list[str] | None = None) -> int:
    steps = list(sys.argv[1:] if argv is None else argv)
    if not steps:
        print("error: no steps; allowed: one or more '<pipelines module> [arguments ...]'",
              file=sys.stderr)
        return 2
    started = time.perf_counter()
    # SIGTERM ends the steps as Ctrl-C does, the joblib workers they share included
    with interruptible(), workers_die_with_parent():
        for step in steps:
            step_started = time.perf_counter()
            code = run_step(step)
            print(f"[{time.perf_counter() - step_started:.1f} s] {step}", flush=True)
            if code != 0:
                print(f"error: step {step!r} failed (exit code {code}); later steps not run",
                      file=sys.stderr)
                return code
    print(f"[{time.perf_counter() - started:.1f} s] all {len(steps)} steps", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
