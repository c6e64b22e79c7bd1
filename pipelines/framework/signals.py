"""Interrupts: SIGTERM taken as Ctrl-C, the workers stopped, the shell's exit code."""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from collections.abc import Iterator

from pipelines.framework.workers import stop_workers


class Terminated(KeyboardInterrupt):
    """SIGTERM (``kill``, ``timeout``, ``scancel``) raised as a KeyboardInterrupt, so that it
    takes the way out Ctrl-C takes."""


def _raise_terminated(signum, frame) -> None:
    raise Terminated(signal.Signals(signum).name)


@contextlib.contextmanager
def interruptible() -> Iterator[None]:
    """Run the body with SIGTERM raised like SIGINT; on either, stop the workers and exit.
    (A SIGKILL, which no handler sees, ends the workers through :func:`workers_die_with_parent`.)

    Prints one line (``interrupted by SIGTERM ...``) and raises ``SystemExit(128 + signal)``,
    the shell's code for a process ended by that signal (143, 130). Every output is written
    atomically, so an interrupted run leaves no partial file, and a rerun resumes from the
    tasks cached so far. Outside the main thread, where Python cannot set a handler, SIGTERM is
    left as it is.
    """
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _raise_terminated) if in_main_thread else None
    try:
        yield
    except KeyboardInterrupt as interrupt:
        stop_workers()
        number = signal.SIGTERM if isinstance(interrupt, Terminated) else signal.SIGINT
        print(f"interrupted by {number.name}: workers stopped; a rerun resumes from the cached "
              "tasks", file=sys.stderr, flush=True)
        raise SystemExit(128 + number) from None
    finally:
        if in_main_thread:
            signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)
