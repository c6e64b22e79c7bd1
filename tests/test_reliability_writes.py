"""Outputs that cannot be written are one line, exit code 2, and leave nothing to trust.

The tests run as root, whom file modes do not stop: a folder that cannot be created is one
below a regular file, and a read-only file system, a missing permission and a full disk are
OSErrors injected at the atomic write every output goes through.
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil

import pytest
from conftest import files_under

from pipelines import run_steps, verify
from pipelines.framework import files, runner
from pipelines.framework import outputs as outputs_module
from pipelines.framework.files import WRITABLE
from rrc.io import atomic_path, refused_write, unwritable


def _one_error_line(finished) -> str:
    lines = finished.stderr.strip().splitlines()
    assert finished.returncode == 2, finished.stderr[-2000:]
    assert len(lines) == 1, finished.stderr[-2000:]
    return lines[0]


@pytest.fixture
def a_file(tmp_path):
    path = tmp_path / "a_file"
    path.write_text("not a folder\n")
    return path


@pytest.mark.slow
@pytest.mark.parametrize("key", ["hydra.run.dir", "paths.outputs"])
def test_a_folder_below_a_file_is_one_line_before_anything_is_written(run_module, outputs_dir,
                                                                      a_file, key):
    arguments = [f"{key}={a_file / 'below'}"]
    if key == "paths.outputs":
        finished = run_module("pipelines.fig3", *arguments, outputs=None)
    else:
        finished = run_module("pipelines.fig3", *arguments)
    line = _one_error_line(finished)
    assert line.startswith(f"error: {key}: got '{a_file / 'below'}'")
    assert f"({a_file} is a file, not a folder); allowed: a directory path" in line
    assert files_under(outputs_dir) == []


@pytest.mark.slow
def test_a_sweep_folder_below_a_file_stops_the_multirun_before_its_first_job(run_module,
                                                                             outputs_dir, a_file):
    line = _one_error_line(run_module("pipelines.fig3", "-m", "seed=1,2",
                                      f"hydra.sweep.dir={a_file / 'sweep'}"))
    assert line.startswith(f"error: hydra.sweep.dir: got '{a_file / 'sweep'}'")
    assert files_under(outputs_dir) == []


@pytest.mark.slow
def test_a_results_folder_that_is_a_file_is_one_line_exit_2(run_module, outputs_dir):
    (outputs_dir / "results").write_text("a file where the results folder should be\n")
    line = _one_error_line(run_module("pipelines.fig3"))
    assert line == (f"error: {outputs_dir / 'results' / 'fig3'}: a file stands where a folder "
                    f"should be; allowed: {WRITABLE}")
    assert not (outputs_dir / "runs").exists() or not files_under(outputs_dir / "runs")


REFUSALS = {errno.EROFS: "read-only file system", errno.EACCES: "permission denied",
            errno.ENOSPC: "no space left on the device (disk full)"}


def _refusing(number: int, refused: str):
    """An ``atomic_path`` that refuses, with ``number``, every file whose path ends with
    ``refused``."""
    @contextlib.contextmanager
    def refusing_atomic_path(path):
        with atomic_path(path) as temporary:
            yield temporary
            if str(path).endswith(refused):
                raise OSError(number, os.strerror(number), str(temporary))
    return refusing_atomic_path


@pytest.fixture(scope="module")
def clean_fig3(tmp_path_factory):
    """The outputs of one clean Figure 3 run, copied by each test that spoils a second run."""
    outputs = tmp_path_factory.mktemp("clean") / "outputs"
    assert run_steps.run_step(f"fig3 paths.outputs={outputs} progress=false") == 0
    return outputs


@pytest.mark.parametrize("number", REFUSALS, ids=[errno.errorcode[n] for n in REFUSALS])
def test_a_refused_write_of_the_results_is_one_line_and_leaves_no_set_to_trust(
        clean_fig3, tmp_path, monkeypatch, capsys, number):
    outputs = tmp_path / "outputs"
    shutil.copytree(clean_fig3, outputs)
    step = f"fig3 paths.outputs={outputs} progress=false"
    results = outputs / "results" / "fig3"
    assert (results / "pipeline.json").exists()
    capsys.readouterr()
    # the second table of the results cannot be written: the first one is already new
    monkeypatch.setattr(files, "atomic_path", _refusing(number, "results/fig3/pairs.csv"))
    assert run_steps.run_step(f"{step} seed=5") == 2
    error = capsys.readouterr().err.strip().splitlines()[-1]
    assert error == f"error: {results / 'pairs.csv'}: {REFUSALS[number]}; allowed: {WRITABLE}"
    assert not (results / "pipeline.json").exists()  # verify finds no complete set here
    assert not list(outputs.rglob("*.tmp"))
    assert len(list((outputs / "runs" / "fig3").iterdir())) == 1  # only the clean run's folder


def test_a_cache_entry_that_cannot_be_written_stops_the_run_with_one_line(tmp_path,
                                                                         monkeypatch, capsys):
    outputs = tmp_path / "outputs"

    def write_nothing(frame, path, *_):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    monkeypatch.setattr(runner, "write_cache_entry", write_nothing)
    code = run_steps.run_step(f"fig5 experiment=fig5_smoke n_jobs=1 progress=false "
                              f"paths.outputs={outputs}")
    assert code == 2
    error = capsys.readouterr().err.strip().splitlines()[-1]
    assert error.startswith(f"error: {outputs / 'cache' / 'tasks' / 'fig5'}")
    assert error.endswith(f".csv: no space left on the device (disk full); allowed: {WRITABLE}")
    assert not (outputs / "runs").exists() or not files_under(outputs / "runs")


@pytest.mark.parametrize("table", ["results", "pairs"])
def test_a_folder_where_an_output_file_goes_is_one_line_exit_2(tmp_path, capsys, table):
    outputs = tmp_path / "outputs"
    in_the_way = outputs / "results" / "fig3" / f"{table}.csv"
    (in_the_way / "inside").mkdir(parents=True)
    code = run_steps.run_step(f"fig3 paths.outputs={outputs} progress=false")
    assert code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines[-1] == (f"error: {in_the_way}: a folder stands where a file should be; "
                         f"allowed: {WRITABLE}")
    assert not any("Traceback" in line for line in lines)
    assert not (outputs / "runs").exists() or not files_under(outputs / "runs")
    assert not (outputs / "results" / "fig3" / "pipeline.json").exists()


def test_a_figure_the_disk_refuses_leaves_tables_with_their_provenance(tmp_path, monkeypatch,
                                                                          capsys):
    """On a nearly full disk the tables fit but the figure does not: exit 2, and the tables
    written have their provenance.json, so verify checks a set it can trace."""
    outputs = tmp_path / "outputs"

    def disk_full(figures, folder):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), f"{folder}/figures/fig3.png")

    monkeypatch.setattr(outputs_module, "save_figures", disk_full)
    assert run_steps.run_step(f"fig3 paths.outputs={outputs} progress=false") == 2
    assert capsys.readouterr().err.strip().splitlines()[-1].endswith(
        f"no space left on the device (disk full); allowed: {WRITABLE}")
    results = outputs / "results" / "fig3"
    assert (results / "results.csv").exists() and (results / "pipeline.json").exists()
    assert (results / "provenance.json").exists()


def test_verify_refuses_a_set_without_its_provenance(tmp_path, capsys):
    outputs = tmp_path / "outputs"
    assert run_steps.run_step(f"fig3 paths.outputs={outputs} progress=false") == 0
    assert verify.main(["--outputs", str(outputs)]) == 0
    (outputs / "results" / "fig3" / "provenance.json").unlink()
    capsys.readouterr()
    assert verify.main(["--outputs", str(outputs)]) == 1
    [line] = [line for line in capsys.readouterr().out.splitlines() if "provenance" in line]
    assert line.startswith("FAIL  fig3: the saved results are complete -- ")
    assert "provenance.json: missing" in line


# --- the helpers --------------------------------------------------------------------------------


def test_atomic_path_names_the_destination_not_its_temporary_file(tmp_path):
    target = tmp_path / "table.csv"
    with pytest.raises(OSError) as caught, atomic_path(target) as temporary:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(temporary))
    assert caught.value.filename == str(target) and caught.value.errno == errno.ENOSPC
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(OSError) as caught, atomic_path(target):
        raise OSError(errno.EIO, "elsewhere", str(tmp_path / "input"))  # not this file's
    assert caught.value.filename == str(tmp_path / "input")


@pytest.mark.parametrize("number, what", [*REFUSALS.items(), (errno.EPERM, "permission denied"),
                                          (errno.EDQUOT, "disk quota exceeded")])
def test_a_refused_write_says_what_is_wrong(number, what):
    assert refused_write(OSError(number, os.strerror(number), "out/x.csv")) == f"out/x.csv: {what}"


@pytest.mark.parametrize("number", [errno.ENOENT, errno.EIO, None])
def test_other_errors_are_not_called_refused_writes(number):
    assert refused_write(OSError(number, "something else", "x")) == ""


def test_unwritable_looks_at_the_deepest_existing_part(tmp_path, a_file):
    assert unwritable(tmp_path / "new" / "folder") == ""
    assert unwritable(a_file / "x" / "y") == f"{a_file} is a file, not a folder"
    assert unwritable(a_file) == f"{a_file} is a file, not a folder"
