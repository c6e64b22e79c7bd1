"""Run the benchmarks: ``python -m benchmarks [name ...]``.

Without names every ``benchmarks/bench_*.py`` runs; a name is a module's suffix
(``choice`` for ``bench_choice.py``). Each module's ``main()`` prints its timings.
"""

from __future__ import annotations

import importlib
import os
import sys
from pathlib import Path

_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def available() -> list[str]:
    """Names of the benchmark modules, sorted."""
    folder = Path(__file__).parent
    return sorted(path.stem.removeprefix("bench_") for path in folder.glob("bench_*.py"))


def main(argv: list[str] | None = None) -> int:
    names = list(sys.argv[1:] if argv is None else argv)
    known = available()
    if {"-h", "--help"} & set(names):
        print(f"{__doc__.strip()}\n\nbenchmarks: {', '.join(known)}")
        return 0
    unknown = [name for name in names if name not in known]
    if unknown:
        print(f"error: unknown benchmark {', '.join(unknown)}; allowed: {', '.join(known)}",
              file=sys.stderr)
        return 2
    settings = ", ".join(f"{name}={os.environ[name]}" for name in _THREAD_VARIABLES
                         if name in os.environ)
    print(f"thread settings: {settings or 'none set'} (OPENBLAS/OMP settings may slow numpy; "
          "timings depend on the machine's load)")
    for name in names or known:
        print(f"== {name}")
        importlib.import_module(f"benchmarks.bench_{name}").main()
    return 0


if __name__ == "__main__":
    sys.exit(main())
