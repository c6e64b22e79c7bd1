#!/usr/bin/env bash
# Create, check or repair the virtual environment in .venv (called by every Makefile target that
# needs it). Usage: scripts/venv.sh PYTHON VENV (PYTHON may be empty: see below)
#
# The stamp VENV/.installed records what the environment was built from: the interpreter's full
# version and path, the sha256 of requirements.lock and of pyproject.toml, and the build's
# status. The environment is rebuilt from scratch when the stamp is missing, when the last build
# did not finish ("status building": it failed or was interrupted), when the interpreter, the lock
# or pyproject.toml differs from the stamp, or when the venv's own interpreter no longer starts.
# A build byte-compiles the venv (python -m compileall writes the caches even under
# PYTHONDONTWRITEBYTECODE=1, and Python still reads them), so no later process compiles numpy,
# scipy, pandas, matplotlib or Hydra from source.
set -euo pipefail

PYTHON=${1?usage: scripts/venv.sh PYTHON VENV}
VENV=${2:?usage: scripts/venv.sh PYTHON VENV}
STAMP=$VENV/.installed
# No PYTHON given (an empty first argument): the interpreter the venv was built with, while it
# still exists, else python3. A PYTHON given explicitly that differs from it rebuilds the venv.
if [[ -z $PYTHON ]]; then
  built_with=""  # a fresh clone has no stamp (and sed on a missing file would end the script)
  if [[ -f $STAMP ]]; then built_with=$(sed -n 's/^python [^ ]* //p' "$STAMP" | head -1); fi
  if [[ -n $built_with && -x $built_with ]]; then PYTHON=$built_with; else PYTHON=python3; fi
fi
# The oldest interpreter requirements.lock was compiled for (pyproject.toml's requires-python).
MIN_VERSION=3.11.2

if ! command -v "$PYTHON" >/dev/null 2>&1; then
  echo "venv: PYTHON=$PYTHON: not found; allowed: a Python $MIN_VERSION or newer (make ... PYTHON=/path/to/python3)" >&2
  exit 2
fi
# One line for a Python that is too old (or not a Python at all); a newer minor version is
# allowed with a warning, since the lock was compiled for 3.11.
if ! "$PYTHON" -c "import sys; sys.exit(0 if sys.version_info >= (3, 11, 2) else 1)" 2>/dev/null; then
  got=$("$PYTHON" -c 'import platform; print(platform.python_version())' 2>/dev/null || echo "not a Python")
  echo "venv: PYTHON=$PYTHON is $got; allowed: Python $MIN_VERSION or newer (make ... PYTHON=/path/to/python3)" >&2
  exit 2
fi

want() {
  "$PYTHON" - "$@" <<'EOF'
import hashlib, os, platform, sys
lock, pyproject = sys.argv[1:3]
digest = lambda p: hashlib.sha256(open(p, "rb").read()).hexdigest()
print(f"python {platform.python_version()} {os.path.realpath(sys.executable)}")
print(f"requirements.lock {digest(lock)}")
print(f"pyproject.toml {digest(pyproject)}")
EOF
}
expected="$(want requirements.lock pyproject.toml)
status ok"

if [[ -f $STAMP ]] && [[ "$(cat "$STAMP")" == "$expected" ]] && "$VENV/bin/python" -c "" 2>/dev/null; then
  exit 0
fi

if [[ -e $VENV ]]; then
  if [[ -f $STAMP ]]; then
    changes=$( { diff <(echo "$expected") "$STAMP" || true; } )
    had=$(sed -n 's/^> //p' <<<"$changes" | head -1)
    now=$(sed -n 's/^< //p' <<<"$changes" | head -1)
    echo "venv: rebuilding $VENV (built from '${had:-nothing recorded}', now '${now}')" >&2
  else
    echo "venv: rebuilding $VENV (it has no record of a finished build)" >&2
  fi
  rm -rf "$VENV"
fi

if ! "$PYTHON" -c "import ensurepip, venv" 2>/dev/null; then
  echo "venv: $PYTHON cannot create a virtual environment (no ensurepip); allowed: a Python with venv (on Debian: apt-get install python3-venv)" >&2
  exit 2
fi

echo "venv: creating $VENV with $("$PYTHON" -c 'import platform; print(platform.python_version())') from requirements.lock" >&2
"$PYTHON" -m venv "$VENV"
printf '%s\nstatus building\n' "$(want requirements.lock pyproject.toml)" > "$STAMP"
"$VENV/bin/python" -m pip install --quiet --upgrade pip
"$VENV/bin/python" -m pip install --quiet -r requirements.lock
"$VENV/bin/python" -m pip install --quiet --no-deps -e .
"$VENV/bin/python" -m compileall -q -j 0 "$VENV/lib" >/dev/null
echo "$expected" > "$STAMP"
echo "venv: ready ($VENV)" >&2
