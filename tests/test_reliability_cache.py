"""Every cache entry is verified on read: task CSVs and Figure 2's arm pools.

A corrupt, truncated, empty or wrong-schema entry, an entry copied from another task's (or
pool's) file, one written by other code, and one that cannot be read at all (a directory in its
place, an OSError) is logged as one line naming the file, discarded and recomputed, and the
run's results equal a clean run's.
"""

from __future__ import annotations

import contextlib
import errno
import json
import logging
import os
import shutil
import signal
import uuid
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import compose_config
from omegaconf import OmegaConf

from pipelines import fig2, fig5
from pipelines.fig2 import tasks as fig2_tasks
from pipelines.framework import cache, run_tasks
from rrc.envs.arm import planning
from rrc.envs.arm.features import ArmEnvironment
from rrc.envs.arm.kinematics import N_JOINTS

FIGURE = "reliability_cache_test"

# --- the task cache ---------------------------------------------------------------------------


def config(outputs: Path) -> OmegaConf:
    return OmegaConf.create({"seed": 3, "n_jobs": 1, "progress": False,
                             "paths": {"outputs": str(outputs)}})


def draws_task(task: dict, rng: np.random.Generator, context: dict) -> pd.DataFrame:
    """40 random floats per task (more than 300 bytes of CSV), and a file per call."""
    Path(context["calls"], f"{task['index']}-{uuid.uuid4().hex}").touch()
    return pd.DataFrame({"draw": rng.normal(size=40), "row": np.arange(40)})


def calls(folder: Path) -> list[int]:
    return sorted(int(path.name.split("-")[0]) for path in folder.iterdir())


def _truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[:300])


def _flip_a_digit(path: Path) -> None:
    data = bytearray(path.read_bytes())
    position = data.rindex(b"5")  # a digit of the last rows' floats or row numbers
    data[position] = ord("6")
    path.write_bytes(bytes(data))


def _empty(path: Path) -> None:
    path.write_bytes(b"")


def _rename_a_column(path: Path) -> None:
    """Another schema with an intact marker hash: only the rows/columns check can catch it."""
    marker, _, body = path.read_bytes().partition(b"\n")
    body = body.replace(b"draw,row", b"value,row", 1)
    header = json.loads(marker[len(cache._MARKER_PREFIX):])
    header["sha256"] = cache._content_hash(body, path.stem)
    path.write_bytes(cache._MARKER_PREFIX + json.dumps(header).encode() + b"\n" + body)


def _plain_csv(path: Path) -> None:
    """The right table but without its marker (as an unverifiable older cache would be)."""
    _, _, body = path.read_bytes().partition(b"\n")
    path.write_bytes(body)


def _copy_of_another_task(path: Path) -> None:
    """``cp <entry A> <entry B>``: a whole, valid entry, of another task."""
    other = min(entry for entry in path.parent.glob("*.csv") if entry != path)
    shutil.copyfile(other, path)


def _other_code(path: Path) -> None:
    """The same task's entry with an intact hash, as another version of the code wrote it."""
    marker, _, body = path.read_bytes().partition(b"\n")
    header = json.loads(marker[len(cache._MARKER_PREFIX):])
    header["code"] = "pipelines.elsewhere.draws_task:0123456789abcdef:fedcba9876543210"
    path.write_bytes(cache._MARKER_PREFIX + json.dumps(header).encode() + b"\n" + body)


def _directory(path: Path) -> None:
    """A directory (with a file in it) where the entry was."""
    path.unlink()
    path.mkdir()
    (path / "inside.csv").write_text("x\n1\n")


DAMAGES = {"truncated": _truncate, "corrupt": _flip_a_digit, "empty": _empty,
           "wrong_schema": _rename_a_column, "no_marker": _plain_csv,
           "copied_from_another_task": _copy_of_another_task, "other_code": _other_code,
           "a_directory": _directory}


@pytest.fixture
def call_dir(tmp_path):
    folder = tmp_path / "calls"
    folder.mkdir()
    return folder


def _run(outputs: Path, call_dir: Path) -> pd.DataFrame:
    tasks = [{"index": i} for i in range(3)]
    return run_tasks(draws_task, tasks, cfg=config(outputs), context={"calls": str(call_dir)},
                     figure=FIGURE)


def _discard_records(caplog) -> list[logging.LogRecord]:
    return [record for record in caplog.records if "discarding cache entry" in record.message]


@contextlib.contextmanager
def returns_within(seconds: int, what: str):
    """Fail (TimeoutError) when the block does not return within ``seconds``: a read of a FIFO
    blocks an open for ever, and /dev/zero has no end."""
    def too_long(signum, frame):
        raise TimeoutError(f"{what} did not return")

    previous = signal.signal(signal.SIGALRM, too_long)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


@pytest.mark.parametrize("damage", DAMAGES)
def test_a_damaged_task_entry_is_logged_discarded_and_recomputed(tmp_path, call_dir, caplog,
                                                                damage):
    clean = _run(tmp_path / "out", call_dir)
    entries = sorted((tmp_path / "out" / "cache" / "tasks" / FIGURE).glob("*.csv"))
    assert len(entries) == 3
    damaged = entries[1]
    DAMAGES[damage](damaged)
    with caplog.at_level(logging.WARNING, logger="pipelines.framework.cache"):
        again = _run(tmp_path / "out", call_dir)
    pd.testing.assert_frame_equal(again, clean)
    records = _discard_records(caplog)
    assert len(records) == 1 and str(damaged) in records[0].message
    # Only the damaged task ran again; its entry is whole now.
    assert len(calls(call_dir)) == 4 and len(calls(call_dir)) - len(set(calls(call_dir))) == 1
    assert cache.read_cache_entry(damaged) is not None


@pytest.mark.parametrize("error", [errno.EACCES, errno.EIO, errno.EISDIR])
def test_an_entry_that_cannot_be_read_is_logged_discarded_and_recomputed(
        tmp_path, call_dir, caplog, monkeypatch, error):
    clean = _run(tmp_path / "out", call_dir)
    unreadable = sorted((tmp_path / "out" / "cache" / "tasks" / FIGURE).glob("*.csv"))[2]
    task_index = int(cache.read_cache_entry(unreadable)["index"].iloc[0])  # names are hashes
    read_bytes = Path.read_bytes

    def fail_once_on_the_entry(path):
        if path == unreadable and not getattr(fail_once_on_the_entry, "failed", False):
            fail_once_on_the_entry.failed = True
            raise OSError(error, os.strerror(error), str(path))
        return read_bytes(path)

    monkeypatch.setattr(Path, "read_bytes", fail_once_on_the_entry)
    with caplog.at_level(logging.WARNING, logger="pipelines.framework.cache"):
        again = _run(tmp_path / "out", call_dir)
    pd.testing.assert_frame_equal(again, clean)
    [record] = _discard_records(caplog)
    assert str(unreadable) in record.message and os.strerror(error) in record.message
    assert calls(call_dir) == sorted([0, 1, 2, task_index])  # only that task ran again


def test_a_copied_entry_is_named_as_another_task_s(tmp_path, call_dir, caplog):
    _run(tmp_path / "out", call_dir)
    first, second = sorted((tmp_path / "out" / "cache" / "tasks" / FIGURE).glob("*.csv"))[:2]
    shutil.copyfile(first, second)
    with caplog.at_level(logging.WARNING, logger="pipelines.framework.cache"):
        assert cache.read_cache_entry(second) is None
    [record] = _discard_records(caplog)
    assert f"{second}: the entry of another task ({first.stem})" in record.message
    assert not second.exists() and cache.read_cache_entry(first) is not None


def test_an_intact_entry_is_read_without_a_log_line_or_a_call(tmp_path, call_dir, caplog):
    clean = _run(tmp_path / "out", call_dir)
    with caplog.at_level(logging.WARNING, logger="pipelines.framework.cache"):
        again = _run(tmp_path / "out", call_dir)
    pd.testing.assert_frame_equal(again, clean)
    assert _discard_records(caplog) == []
    assert calls(call_dir) == [0, 1, 2]


def test_the_table_a_write_returns_is_the_table_a_read_gives(tmp_path):
    """The computing path returns what write_cache_entry parsed from its own bytes; a rerun
    reads the file: both must be the same table, awkward values and dtypes included."""
    rng = np.random.default_rng(7)
    frame = pd.DataFrame({
        "x": np.concatenate([rng.normal(size=5) * 10.0 ** rng.integers(-300, 300, 5),
                             [-0.0, np.inf, -np.inf, np.nan, 1 / 3]]),
        "n": np.arange(10) - 5,
        "flag": [True, False] * 5,
        "label": ["1", "a,b", 'quoted "x"', "", None, "nan", "2.50", "-0", "TRUE", "x\ny"],
        "mixed": [1, 2.5, None, 4, 5, 6, 7, 8, 9, 10],
    })
    path = tmp_path / f"{'0' * 64}.csv"
    written = cache.write_cache_entry(frame, path, "code", ["n"])
    read = cache.read_cache_entry(path, "code")
    assert read is not None and written.equals(read)
    assert list(written.dtypes) == list(read.dtypes)


def test_a_fig5_cache_file_cut_to_300_bytes_is_recomputed_to_the_clean_table(tmp_path, caplog):
    """The user whose disk filled up: one fig5 task entry cut to its first 300 bytes."""
    cfg = compose_config("fig5", [f"paths.outputs={tmp_path}", "n_jobs=1", "progress=false",
                                  "experiment=fig5_smoke"])
    fig5.validate(cfg)
    clean = fig5.run(fig5.validate(cfg))["results"]
    entries = sorted((tmp_path / "cache" / "tasks" / fig5.FIGURE).glob("*.csv"))
    assert entries
    _truncate(entries[0])
    with caplog.at_level(logging.WARNING, logger="pipelines.framework.cache"):
        again = fig5.run(fig5.validate(cfg))["results"]
    pd.testing.assert_frame_equal(again, clean)
    records = _discard_records(caplog)
    assert len(records) == 1 and str(entries[0]) in records[0].message


# --- the arm pools (Figure 2) -----------------------------------------------------------------


START = np.array([-1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8])
GOAL = np.array([1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8])


@pytest.fixture(scope="module")
def pool():
    environment = ArmEnvironment("reliability", 0.05, [0.6, 0.1, 0.0], [0.0, 0.0, 1.0],
                                 START, GOAL)
    initials = planning.initial_trajectories(environment, 5, np.zeros((1, N_JOINTS)))
    return planning.merge_pools([
        planning.unoptimized_pool(environment, initials),
        planning.optimize_for_thetas(environment, np.eye(3)[:1], initials, max_iterations=10)])


def _truncate_pool(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _flip_a_pool_byte(path: Path) -> None:
    """One bit of the stored features changed (a bad sector, say)."""
    data = bytearray(path.read_bytes())
    features = np.load(path)["features"].tobytes()
    data[data.index(features) + 5] ^= 0x01
    path.write_bytes(bytes(data))


def _save_raw(path: Path, **arrays) -> None:
    with open(path, "wb") as handle:
        np.savez(handle, **arrays)


def _pool_arrays(pool) -> dict:
    return {"trajectories": pool.trajectories, "features": pool.features,
            "source_thetas": pool.source_thetas, "families": np.asarray(pool.families, bool)}


def _wrong_shapes(path: Path, pool) -> None:
    """A digest that matches, but features without their third column."""
    arrays = {**_pool_arrays(pool), "features": pool.features[:, :2]}
    _save_raw(path, key=np.array(path.stem),
              digest=np.array(planning._pool_digest(arrays, path.stem)), **arrays)


def _no_digest(path: Path, pool) -> None:
    _save_raw(path, **_pool_arrays(pool))


def _pool_of_another_key(path: Path, pool) -> None:
    """``cp <pool A> <pool B>``: a whole, valid pool file, of another key."""
    other = path.with_name(f"other-{path.name}")
    planning.save_pool(pool, other)
    other.replace(path)


def _directory_pool(path: Path) -> None:
    path.unlink()
    path.mkdir()
    (path / "inside.npz").write_bytes(b"")


POOL_DAMAGES = {"truncated": _truncate_pool, "corrupt": _flip_a_pool_byte, "empty": _empty,
                "wrong_schema": _wrong_shapes, "no_digest": _no_digest,
                "copied_from_another_key": _pool_of_another_key, "a_directory": _directory_pool}


def _damage_pool(name: str, path: Path, pool) -> None:
    damage = POOL_DAMAGES[name]
    if name in ("wrong_schema", "no_digest", "copied_from_another_key"):
        damage(path, pool)
    else:
        damage(path)


@pytest.mark.parametrize("damage", POOL_DAMAGES)
def test_a_damaged_pool_is_a_clear_error_naming_the_file(tmp_path, pool, damage):
    path = tmp_path / "pool.npz"
    planning.save_pool(pool, path)
    _damage_pool(damage, path, pool)
    with pytest.raises(planning.CorruptPoolError, match=str(path)):
        planning.load_pool(path)


@pytest.mark.parametrize("damage", POOL_DAMAGES)
def test_fig2_discards_a_damaged_pool_with_one_log_line(tmp_path, pool, caplog, damage):
    path = tmp_path / "pool.npz"
    planning.save_pool(pool, path)
    _damage_pool(damage, path, pool)
    with caplog.at_level(logging.WARNING, logger="pipelines.fig2"):
        assert fig2_tasks.cached_pool(path) is None
    records = _discard_records(caplog)
    assert len(records) == 1 and str(path) in records[0].message
    assert not path.exists()


def test_an_intact_pool_round_trips_exactly(tmp_path, pool):
    path = tmp_path / "pool.npz"
    planning.save_pool(pool, path)
    loaded = fig2_tasks.cached_pool(path)
    for name, array in _pool_arrays(pool).items():
        np.testing.assert_array_equal(getattr(loaded, name), array)


@pytest.mark.parametrize("make", [lambda path: os.mkfifo(path),
                                  lambda path: path.symlink_to("/dev/zero"),
                                  lambda path: path.symlink_to(path.with_name("elsewhere.npz"))],
                         ids=["fifo", "symlink_to_dev_zero", "symlink_to_a_pool"])
def test_only_a_regular_file_is_read_as_a_pool(tmp_path, pool, caplog, make):
    path = tmp_path / "pool.npz"
    planning.save_pool(pool, path)
    path.replace(path.with_name("elsewhere.npz"))
    make(path)
    with returns_within(10, "the read of the pool"):
        with pytest.raises(planning.CorruptPoolError, match="not a regular file"):
            planning.load_pool(path)
        with caplog.at_level(logging.WARNING, logger="pipelines.fig2"):
            assert fig2_tasks.cached_pool(path) is None
    [record] = _discard_records(caplog)
    assert str(path) in record.message and not os.path.lexists(path)
    assert path.with_name("elsewhere.npz").is_file()  # a link's target is left alone


def test_a_pool_larger_than_the_bound_is_not_read(tmp_path, pool, monkeypatch):
    path = tmp_path / "pool.npz"
    planning.save_pool(pool, path)
    monkeypatch.setattr(planning, "MAX_POOL_BYTES", path.stat().st_size - 1)
    monkeypatch.setattr(np, "load", lambda *args, **kwargs: pytest.fail(f"{path} was read"))
    with pytest.raises(planning.CorruptPoolError, match=f"{path}: .* bytes, more than the"):
        planning.load_pool(path)
    monkeypatch.undo()
    assert planning.load_pool(path).trajectories.shape == pool.trajectories.shape


@pytest.fixture(scope="module")
def fig2_smoke(tmp_path_factory):
    outputs = tmp_path_factory.mktemp("fig2_reliability")
    cfg = compose_config("fig2", [f"paths.outputs={outputs}", "n_jobs=1", "progress=false",
                                  "experiment=fig2_smoke"])
    fig2.validate(cfg)
    return fig2.run(fig2.validate(cfg)), cfg, outputs


def _copy_another_pool(pools: list[Path]) -> Path:
    shutil.copyfile(pools[1], pools[0])
    return pools[0]


def _damaged_pool(damage: str, pools: list[Path]) -> Path:
    if damage == "copied_from_another_key":
        return _copy_another_pool(pools)
    _damage_pool(damage, pools[0], None)
    return pools[0]


@pytest.mark.parametrize("damage", ["truncated", "empty", "copied_from_another_key",
                                    "a_directory"])
def test_fig2_recomputes_a_damaged_pool_to_the_clean_tables(fig2_smoke, tmp_path, caplog,
                                                             damage):
    clean, cfg, outputs = fig2_smoke
    copy = tmp_path / "outputs"
    shutil.copytree(outputs / "cache", copy / "cache")
    pools = sorted((copy / "cache" / "arm").glob("*.npz"))
    assert len(pools) == 4
    _damaged_pool(damage, pools)
    cfg = OmegaConf.merge(cfg, {"paths": {"outputs": str(copy)}})
    with caplog.at_level(logging.INFO, logger="pipelines.fig2"):
        again = fig2.run(fig2.validate(cfg))
    assert set(again) == set(clean)
    for name in clean:
        pd.testing.assert_frame_equal(again[name], clean[name])
    records = _discard_records(caplog)
    assert len(records) == 1 and str(pools[0]) in records[0].message
    assert any("3 cached, 1 to optimize" in record.message for record in caplog.records)


# --- what the cache reads: regular files, of a bounded size, of this task's content ----------


@pytest.fixture
def entries(tmp_path, call_dir):
    """A clean run's three entries (in file-name order) and its table."""
    clean = _run(tmp_path / "out", call_dir)
    return sorted((tmp_path / "out" / "cache" / "tasks" / FIGURE).glob("*.csv")), clean


def _in_place_of(path: Path, make) -> None:
    path.unlink()
    make(path)


@pytest.mark.parametrize("make", [lambda path: os.mkfifo(path),
                                  lambda path: path.symlink_to("/dev/zero"),
                                  lambda path: path.symlink_to(path.with_name("elsewhere.csv"))],
                         ids=["fifo", "symlink_to_dev_zero", "symlink_to_a_file"])
def test_only_a_regular_file_is_read_as_an_entry(entries, tmp_path, call_dir, caplog, make):
    paths, clean = entries
    shutil.copyfile(paths[0], paths[0].with_name("elsewhere.csv"))
    _in_place_of(paths[0], make)

    with returns_within(10, "the read of the entry"):
        with caplog.at_level(logging.WARNING, logger="pipelines.framework.cache"):
            again = _run(tmp_path / "out", call_dir)
    pd.testing.assert_frame_equal(again, clean)
    [record] = _discard_records(caplog)
    assert str(paths[0]) in record.message and "not a regular file" in record.message
    assert paths[0].is_file() and not paths[0].is_symlink()  # recomputed into a regular file


def test_an_entry_larger_than_the_bound_is_not_read(entries, monkeypatch, caplog):
    paths, _ = entries
    monkeypatch.setattr(cache, "MAX_ENTRY_BYTES", paths[0].stat().st_size - 1)
    read_bytes = Path.read_bytes
    monkeypatch.setattr(Path, "read_bytes", lambda path: pytest.fail(f"{path} was read")
                        if path == paths[0] else read_bytes(path))
    with caplog.at_level(logging.WARNING, logger="pipelines.framework.cache"):
        assert cache.read_cache_entry(paths[0]) is None
    [record] = _discard_records(caplog)
    assert "bytes, more than the" in record.message


def _given_the_key_of(path: Path, other: Path, rehash: bool) -> None:
    """``cp <other> <path>``, then the marker's task key edited to ``path``'s (and, with
    ``rehash``, its content hash recomputed for that key too)."""
    marker, _, body = other.read_bytes().partition(b"\n")
    header = json.loads(marker[len(cache._MARKER_PREFIX):])
    header["task"] = path.stem
    if rehash:
        header["sha256"] = cache._content_hash(body, path.stem)
    path.write_bytes(cache._MARKER_PREFIX + json.dumps(header).encode() + b"\n" + body)


@pytest.mark.parametrize("rehash", [False, True], ids=["key_edited", "key_and_hash_edited"])
def test_a_copied_entry_given_this_task_s_key_is_told_apart_by_its_content(
        entries, tmp_path, call_dir, caplog, rehash):
    paths, clean = entries
    _given_the_key_of(paths[1], paths[0], rehash)
    with caplog.at_level(logging.WARNING, logger="pipelines.framework.cache"):
        again = _run(tmp_path / "out", call_dir)
    pd.testing.assert_frame_equal(again, clean)
    [record] = _discard_records(caplog)
    assert str(paths[1]) in record.message
    assert ("the content of another task (column index holds" if rehash
            else "content hash mismatch") in record.message
