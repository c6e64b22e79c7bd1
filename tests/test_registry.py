"""The figure registry: each figure's make group, steps and known failures, from its module."""

from __future__ import annotations

import importlib

import pytest

from pipelines import run_steps, verify
from pipelines.framework import registry

PAPER = ["appendix_a", "fig2", "fig3", "fig4", "fig5", "fig6", "fig6_adaptive", "fig6_scenes"]
BEYOND = ["beta_per_kind", "fig4_kinds", "flightpref", "linear_domain"]
# make figure NAME=<name>, in no group
ON_THEIR_OWN = ["linear_domain_inquire", "linear_domain_inquire_lds"]


def test_the_groups_are_the_paper_s_figures_and_the_longer_ones_beyond_it():
    assert [entry.name for entry in registry.group("reproduce")] == PAPER
    assert [entry.name for entry in registry.group("beyond")] == BEYOND
    assert {entry.name for entry in registry.figures()} == {*PAPER, *BEYOND, *ON_THEIR_OWN}
    assert all(entry.module == f"pipelines.{entry.name}" for entry in registry.figures())


def test_make_reproduce_runs_each_figure_s_steps_then_verify_with_the_known_failures():
    steps = run_steps.registered_steps(["reproduce"], [], n_jobs=3)
    sweep = "outputs/multiruns/fig6/make"
    assert steps[:6] == ["appendix_a n_jobs=3", "fig2 n_jobs=3", "fig3", "fig4 n_jobs=3", "fig5",
                         "fig6 -m human.beta0_star=0,2.5,5,7.5 hydra/launcher=joblib "
                         "hydra.launcher.n_jobs=3 hydra.launcher.max_nbytes=1M n_jobs=1 "
                         f"hydra.sweep.dir={sweep}"]
    assert steps[6] == f"aggregate {sweep} --pipeline fig6"
    assert steps[-2] == "aggregate outputs/multiruns/fig6_scenes/make --pipeline fig6_scenes"
    assert steps[-1].startswith("verify --group=reproduce '--known-failure=")
    assert "'--known-failure=fig6: beta_0* = 0: assuming metareasoning'" in steps[-1]
    assert "fig4_kinds: all kinds reaches both" in steps[-1]  # every figure's, as make verify
    assert run_steps.registered_steps([], ["fig3"], n_jobs=2) == ["fig3"]


def test_a_figure_s_claims_module_is_its_package_s_checks_module_when_it_has_one():
    assert registry.figure("fig3").claims_module == "pipelines.fig3"
    assert registry.figure("fig4").claims_module == "pipelines.fig4.checks"
    for entry in registry.figures():
        module = importlib.import_module(entry.claims_module)
        assert module.claims is importlib.import_module(entry.module).claims


def test_a_bad_entry_is_one_line_naming_the_constant(tmp_path):
    path = tmp_path / "probe.py"
    entry = "main = hydra_entry(__name__, config_name='probe')\n"
    path.write_text("FIGURE = 'probe'\n" + entry)
    assert registry.read_entry(path, "pipelines.probe") == registry.Figure(
        "probe", "pipelines.probe", "", ("probe n_jobs={n_jobs}",), ())
    path.write_text("FIGURE = 'probe'\n")  # no Hydra entry: no figure
    assert registry.read_entry(path, "pipelines.probe") is None
    path.write_text(f"FIGURE = 'probe'\nGROUP = 'paper'\n{entry}")
    with pytest.raises(ValueError, match=r"^pipelines.probe.GROUP: got 'paper'; allowed: one of"):
        registry.read_entry(path, "pipelines.probe")
    path.write_text(f"FIGURE = 'probe'\nSTEPS = ['probe'] * 2\n{entry}")
    with pytest.raises(ValueError, match=r"^pipelines.probe.STEPS: got \['probe'\] \* 2; allowed"):
        registry.read_entry(path, "pipelines.probe")
    path.write_text(f"FIGURE = 'probe'\nKNOWN_FAILURES = 'x'\n{entry}")
    with pytest.raises(ValueError, match="KNOWN_FAILURES: got 'x'; allowed: a tuple of strings"):
        registry.read_entry(path, "pipelines.probe")


def test_an_unknown_figure_is_one_line_exit_2(capsys):
    assert run_steps.main(["--figure", "fig99"]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and error[0].startswith("error: --figure: got 'fig99'; allowed: ")


def test_verify_of_a_group_fails_on_a_figure_without_results(tmp_path, capsys):
    (tmp_path / "results").mkdir()
    missing = verify.missing_figures(tmp_path, ["reproduce"])
    assert [claim.figure for claim in missing] == PAPER and not any(c.passed for c in missing)
    assert verify.main(["--outputs", str(tmp_path), "--group", "reproduce"]) == 1
    assert "fig5: the figure's results were saved" in capsys.readouterr().out


def test_only_a_registered_sweep_s_folder_is_emptied_before_its_steps(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    sweep = tmp_path / registry.figure("fig6").sweep
    (sweep / "0").mkdir(parents=True)
    run_steps.empty_sweeps([], ["fig3"])  # no sweep of its own
    assert sweep.is_dir()
    run_steps.empty_sweeps([], ["fig6"])
    assert not sweep.exists()
    (sweep / "0").mkdir(parents=True)  # a plain step naming it (a re-aggregation) keeps it
    assert run_steps.main([f"aggregate {sweep / 'missing'} --pipeline fig6"]) != 0
    assert (sweep / "0").is_dir()


PACKAGE_SHAPE = {"__init__.py", "__main__.py", "config.py", "tasks.py", "figures.py", "checks.py"}
OWN_LAYOUT = {"linear_domain"}  # a second domain's modules (docs/linear_domain.md)


@pytest.mark.parametrize("entry", registry.figures(), ids=lambda entry: entry.name)
def test_a_figure_of_more_than_150_lines_is_a_package_of_config_tasks_figures_and_checks(entry):
    from pathlib import Path

    import pipelines

    root = Path(next(iter(pipelines.__path__)))
    module, package = root / f"{entry.name}.py", root / entry.name
    if module.is_file():
        assert len(module.read_text(encoding="utf-8").splitlines()) <= 150, module.name
        return
    assert package.is_dir(), entry.name
    if entry.name in OWN_LAYOUT:
        return
    assert PACKAGE_SHAPE <= {path.name for path in package.glob("*.py")}, entry.name
    face = importlib.import_module(entry.module)
    for name, home in (("run", "tasks"), ("plot", "figures"), ("claims", "checks"),
                       ("Config", "config"), ("validate", "config"), ("estimate", "config")):
        assert getattr(face, name) is getattr(importlib.import_module(f"{entry.module}.{home}"),
                                              name), f"{entry.name}.{name}"
    assert entry.claims_module == f"{entry.module}.checks"
    # run_tasks names a task's cache folder by its module's FIGURE
    assert importlib.import_module(f"{entry.module}.tasks").FIGURE == face.FIGURE
