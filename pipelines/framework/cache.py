"""The task cache: one verified CSV entry per finished task, keyed by its config and code.

Every finished task of :func:`pipelines.framework.runner.run_tasks` is cached as a CSV under
``<paths.outputs>/cache/tasks/<FIGURE>/<sha256>.csv`` (:func:`task_hash`: the resolved config
but the keys that only enumerate the task list, the task, its index and the code version); a
rerun reads the finished tasks back instead of recomputing them.

Every cache entry is verified on read: its first line is a marker written with it, holding the
key of the task it belongs to (its file name's hash), the code version (the digests of the
source of the task's pipeline modules and of the library, as in the key), the content hash
(sha256) of the CSV below it, its row count and its columns. An entry that cannot be read (a
directory in its place, no permission, an I/O error), has no marker, belongs to another task
(copied from another entry's file) or to other code, does not hash to its marker's, or whose
table does not have the marker's rows and columns (corrupt, truncated, empty, wrong schema) is
logged as one line naming the file, discarded and recomputed. Only a regular file of at most
:data:`MAX_ENTRY_BYTES` is read (a FIFO, a device or a symlink in an entry's place is discarded
unread), the content hash covers the task key as well as the table, and the columns the task
added to its frame (its scalar items) must hold the task's values: an entry copied from another
task and given this task's key in its marker is still told apart by its content.
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import io
import json
import logging
import numbers
import os
import shutil
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pipelines.framework.config import plain_config
from pipelines.framework.files import FLOAT_FORMAT, read_csv
from pipelines.framework.lazymodule import lazy
from rrc.io import atomic_path, not_a_regular_file

pd = lazy("pandas")

log = logging.getLogger(__name__)

_MARKER_PREFIX = b"# rrc task cache "  # the first line of every cache entry, then its JSON
_MARKER_FORMAT = 3  # bump when the marker's content changes
MAX_ENTRY_BYTES = 2**30
"""The largest cache entry read (1 GiB): a larger file in an entry's place is discarded."""

# These keys change where or how fast a run goes, never what it computes.
_KEYS_OUTSIDE_HASH = ("n_jobs", "paths", "progress", "hydra", "allow_large",
                      "allow_negative_beta")


def _content_hash(data: bytes, task: str = "") -> str:
    """sha256 of an entry's table, bound to its ``task`` key (an entry's hash differs from the
    same table's under another task)."""
    return hashlib.sha256(task.encode() + b"\n" + data if task else data).hexdigest()


def _task_scalars(task: Mapping) -> list[tuple[str, Any]]:
    """The task's items that become columns of its frame (:func:`with_task_columns`)."""
    return [(key, value) for key, value in task.items() if _is_scalar(value)]


def write_cache_entry(frame: pd.DataFrame, path: str | os.PathLike, code: str = "",
                      task_columns: Sequence[str] = ()) -> pd.DataFrame:
    """Cache ``frame`` at ``path``: a marker line (task key, code version, content hash, rows,
    columns, the columns the task added), then the CSV. Returns the table the entry holds,
    parsed from the bytes written: the frame :func:`read_cache_entry` reads back from it
    (the same bytes, the same parser), without reading the file again.

    The task key is the file name's stem (the task hash), ``code`` the version of the code that
    computed it, ``task_columns`` the columns holding the task's own values. Written atomically
    (a temporary file and a rename); :func:`read_cache_entry` checks the marker and the content,
    so a file cut short, altered or copied from another task is never trusted.
    """
    path = Path(path)
    body = frame.to_csv(index=False, float_format=FLOAT_FORMAT).encode("utf-8")
    marker = {"format": _MARKER_FORMAT, "task": path.stem, "code": code,
              "sha256": _content_hash(body, path.stem), "rows": len(frame),
              "columns": [str(column) for column in frame.columns],
              "task_columns": [str(column) for column in task_columns]}
    with atomic_path(path) as temporary:
        temporary.write_bytes(_MARKER_PREFIX + json.dumps(marker).encode() + b"\n" + body)
    return _table_of(body)


def _table_of(body: bytes) -> pd.DataFrame:
    """The table of an entry's CSV ``body`` (the bytes below its marker line)."""
    return read_csv(io.BytesIO(body))


def _wrong_task_values(frame: pd.DataFrame, columns: Sequence[str],
                       task: Mapping | None) -> str:
    """The first of the task's ``columns`` whose values in ``frame`` are not the task's, as
    ``"<column> holds <value>, the task's is <value>"``; "" when all are (or no task given)."""
    if task is None:
        return ""
    expected = dict(_task_scalars(task))
    missing = [key for key in expected if key not in frame.columns]
    foreign = [column for column in columns if column not in expected]
    if missing or foreign:
        return (f"no column {missing[0]} of the task" if missing else
                f"a task column {foreign[0]} this task does not have")
    if not columns:
        return ""
    # the task's values as a one-row table read back from CSV: the types a read entry has
    values = read_csv(io.StringIO(pd.DataFrame([{c: expected[c] for c in columns}]).to_csv(
        index=False, float_format=FLOAT_FORMAT)))
    for column in columns:
        want = values[column].iloc[0]
        held = frame[column]
        same = held.isna() if pd.isna(want) else held.astype(str).eq(str(want))
        if not bool(same.all()):
            return f"column {column} holds {held[~same].iloc[0]!r}, the task's is {want!r}"
    return ""


def _verified(data: bytes, task: str, code: str,
              task_items: Mapping | None = None) -> tuple[pd.DataFrame | None, str]:
    """The entry's frame and "" when its content matches its marker, the marker names
    ``task`` (and ``code``, unless empty) and the task columns hold ``task_items``' values
    (when given), else None and why not."""
    first_line, _, body = data.partition(b"\n")
    if not first_line.startswith(_MARKER_PREFIX):
        kind = "empty" if not data else "no marker line: truncated, or not written by this code"
        return None, kind
    try:
        marker = json.loads(first_line[len(_MARKER_PREFIX):])
    except ValueError as error:
        return None, f"unreadable marker ({error})"
    if isinstance(marker, dict) and marker.get("format") != _MARKER_FORMAT:
        return None, (f"a marker of format {marker.get('format')} (older code; this code "
                      f"writes {_MARKER_FORMAT})")
    if not (isinstance(marker, dict)
            and isinstance(marker.get("sha256"), str) and isinstance(marker.get("rows"), int)
            and isinstance(marker.get("columns"), list) and isinstance(marker.get("task"), str)
            and isinstance(marker.get("code"), str)
            and isinstance(marker.get("task_columns"), list)
            and all(isinstance(column, str) for column in marker["task_columns"])):
        return None, "a marker of the wrong schema"
    if marker["task"] != task:
        return None, f"the entry of another task ({marker['task']}): copied or moved here"
    if code and marker["code"] != code:
        return None, f"written by other code ({marker['code']}; this code is {code})"
    if _content_hash(body, task) != marker["sha256"]:
        return None, (f"content hash mismatch ({len(data)} bytes: corrupt, truncated, or "
                      "another task's content)")
    try:
        frame = _table_of(body)
    except ValueError as error:  # pandas' EmptyDataError and ParserError are ValueErrors
        return None, f"unparsable table ({error})"
    columns = [str(column) for column in frame.columns]
    if len(frame) != marker["rows"] or columns != marker["columns"]:
        return None, (f"wrong schema: {len(frame)} rows, columns {columns}; its marker says "
                      f"{marker['rows']} rows, columns {marker['columns']}")
    if not set(marker["task_columns"]) <= set(columns):
        return None, f"task columns {marker['task_columns']} missing from its table"
    if wrong := _wrong_task_values(frame, marker["task_columns"], task_items):
        return None, f"the content of another task ({wrong})"
    return frame, ""


def _not_a_regular_file(path: Path) -> str:
    """Why ``path`` is not read as a cache entry (not a regular file, too large); "" when it
    is read. Raises FileNotFoundError when there is nothing at ``path``."""
    return not_a_regular_file(path, MAX_ENTRY_BYTES, "an entry")


def read_cache_entry(path: str | os.PathLike, code: str = "",
                     task: Mapping | None = None) -> pd.DataFrame | None:
    """The cached frame at ``path``, verified against its marker; None when there is none.

    An entry that is not a regular file (a directory, a FIFO, a device, a symlink) or is larger
    than :data:`MAX_ENTRY_BYTES` is not read. One that cannot be read (no permission, any
    OSError), of another task (its marker names another key than the file name's, or the
    columns from ``task``, when given, hold other values), of other ``code`` (when given), or
    corrupt, truncated, empty or of the wrong schema is logged (one line naming the file) and
    removed, and None is returned so that the task is computed again.
    """
    path = Path(path)
    try:
        reason = _not_a_regular_file(path)
        data = b"" if reason else path.read_bytes()
    except FileNotFoundError:
        return None
    except OSError as error:
        frame, reason = None, f"unreadable ({type(error).__name__}: {error.strerror or error})"
    else:
        frame, reason = (None, reason) if reason else _verified(data, path.stem, code, task)
    if frame is None:
        log.warning("discarding cache entry %s: %s; recomputing it", path, reason)
        discard_entry(path)
    return frame


def discard_entry(path: Path) -> None:
    """Remove a bad cache entry, also a directory standing in its place, so that the entry
    written next can be renamed onto ``path``."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)



def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)


def task_hash(cfg: Any, task: Mapping, index: int, function_name: str = "",
              task_list_keys: Sequence[str] = ()) -> str:
    """The cache key of a task: sha256 over the resolved config (without n_jobs, paths,
    progress, and without ``task_list_keys``), the task dict, its index and ``function_name``
    (the task function's qualified name and source digest).

    ``task_list_keys`` are the config's keys (dotted for a nested one, ``"a.b"``) that only say
    which tasks there are, such as a number of runs: each task carries what it computes in its
    own items (its run index, its reward index), so a task listed again under another value of
    such a key keeps its key, and its cached entry, when its items and index are the same
    (D-41). A figure declares them in :data:`TASK_LIST_KEYS` beside its task function
    (:func:`task_list_keys`). The index stays in the key: a task's random stream is spawned by
    its place in the list.
    """
    config = plain_config(cfg)
    if isinstance(config, dict):
        config = {key: value for key, value in config.items() if key not in _KEYS_OUTSIDE_HASH}
        for key in task_list_keys:
            config = _without(config, key.split("."))
    payload = {
        "config": config,
        "task": dict(task),
        "index": int(index),
        "function": function_name,
    }
    text = json.dumps(payload, sort_keys=True, default=_json_default)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _without(config: dict, path: list[str]) -> dict:
    """``config`` without the key at ``path`` (a copy where it changes; as it is when the key
    is absent)."""
    head, *rest = path
    if head not in config:
        return config
    if not rest:
        return {key: value for key, value in config.items() if key != head}
    if not isinstance(config[head], dict):
        return config
    return {**config, head: _without(config[head], rest)}


TASK_LIST_KEYS = "TASK_LIST_KEYS"
"""The name of a task function's module's tuple of its task-list keys (:func:`task_hash`)."""


def task_list_keys(fn: Callable) -> tuple[str, ...]:
    """The task-list keys the module of the task function ``fn`` declares in its
    :data:`TASK_LIST_KEYS` (none when it declares none); ValueError when they are not a tuple
    of strings."""
    keys = getattr(sys.modules.get(fn.__module__), TASK_LIST_KEYS, ())
    if not isinstance(keys, tuple | list) or not all(isinstance(key, str) and key
                                                     for key in keys):
        raise ValueError(f"{fn.__module__}.{TASK_LIST_KEYS}: got {keys!r}; allowed: a tuple "
                         "of config keys")
    return tuple(keys)


def _is_scalar(value: Any) -> bool:
    return value is None or isinstance(value, str | bool | numbers.Number | np.generic)


def with_task_columns(frame: pd.DataFrame, task: Mapping) -> tuple[pd.DataFrame, list[str]]:
    """The frame with the task's scalar items as columns where it lacks them, and the names
    of the columns added."""
    frame, added = frame.copy(), []
    for position, (key, value) in enumerate(_task_scalars(task)):
        if key not in frame.columns:
            frame.insert(min(position, len(frame.columns)), key, value)
            added.append(key)
    return frame, added



@functools.cache
def library_digest() -> str:
    """A digest of the library's source (every ``rrc/**/*.py``): part of every cache key, so a
    change to the code a task calls invalidates its cached result."""
    import rrc

    digest = hashlib.sha256()
    root = Path(next(iter(rrc.__path__))).resolve()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


# The pipeline packages whose source is not in a task's key: the framework (the runner, the
# cache, the schemas; a task's values depend on the config, which is in the key) and the plots
# (drawn from the aggregated tables, after every task).
UNKEYED_PACKAGES = ("pipelines.framework", "pipelines.plots")


def _module_file(name: str, root: Path) -> Path | None:
    """The source file of module ``name`` (``pipelines.a.b``) under ``root``, the directory
    holding the ``pipelines`` package: ``a/b.py`` or ``a/b/__init__.py``; None if neither."""
    base = root.joinpath(*name.split("."))
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def _imported_names(path: Path, module: str) -> set[str]:
    """The absolute names of every module ``path`` (module ``module``) imports, at any depth of
    its code (a function's own import too), with ``from x import y`` giving ``x`` and ``x.y``
    (``y`` may be a submodule); read from its syntax tree, nothing is imported."""
    import ast

    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_bytes(), filename=str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[:len(parts) - node.level + 1])
                source = f"{base}.{node.module}" if node.module else base
            else:
                source = node.module or ""
            names.add(source)
            names.update(f"{source}.{alias.name}" for alias in node.names)
    return names


def pipeline_sources(path: Path, module: str, root: Path, top: str = "pipelines",
                     unkeyed: Sequence[str] = UNKEYED_PACKAGES) -> list[Path]:
    """The source files a task function's module computes with: its own (``path``, module
    ``module``), then every module of package ``top`` it imports, and those they import, in
    turn, but the ``unkeyed`` packages; sorted, each once (``root`` holds ``top``)."""
    def keyed(name: str) -> bool:
        return (name == top or name.startswith(top + ".")) and not any(
            name == skip or name.startswith(skip + ".") for skip in unkeyed)

    found, pending = {path.resolve()}, [(path, module)]
    while pending:
        current, name = pending.pop()
        for imported in _imported_names(current, name):
            source = _module_file(imported, root) if keyed(imported) else None
            if source is not None and source.resolve() not in found:
                found.add(source.resolve())
                pending.append((source, imported))
    return sorted(found)


def function_name(fn: Callable) -> str:
    """The task function's qualified name, a digest of the source of its module and of every
    pipeline module it imports (:func:`pipeline_sources`: a figure's helper modules, the
    shared ones such as ``pipelines.groups``), and the library's digest: editing any code a
    task computes with invalidates its cached tasks."""
    module = sys.modules.get(fn.__module__)
    spec = getattr(module, "__spec__", None)
    module_name = spec.name if spec is not None else fn.__module__
    digest = hashlib.sha256()
    try:
        path = Path(inspect.getsourcefile(fn) or "").resolve()
        top = module_name.partition(".")[0]
        package = sys.modules.get(top)
        root = (Path(next(iter(package.__path__))).resolve().parent
                if hasattr(package, "__path__") else path.parent)
        for source in pipeline_sources(path, module_name, root, top):
            digest.update(source.relative_to(root).as_posix().encode())
            digest.update(source.read_bytes())
    except (OSError, TypeError, ValueError, SyntaxError):  # no source to read: the name alone
        digest = hashlib.sha256()
    return f"{module_name}.{fn.__qualname__}:{digest.hexdigest()[:16]}:{library_digest()}"
