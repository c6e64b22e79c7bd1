"""The resource estimate before work: absurd sizes stop with one line, the paper's sizes run."""

from __future__ import annotations

import importlib
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pipelines.framework import CONF_DIR, ConfigError, Resources, check_resources
from pipelines.framework.overrides import job_configs
from pipelines.framework.resources import NOT_SIZES, WORK_BOUND, key_to_lower

ROOT = Path(__file__).resolve().parents[1]
PIPELINES = ("appendix_a", "beta_per_kind", "fig2", "fig3", "fig4", "fig4_kinds", "fig5",
             "fig6", "fig6_adaptive", "fig6_scenes", "flightpref", "linear_domain")

# The sizes a reliability review found accepted (issue: "no bounds on what a run may ask for"),
# each with the key the error must name.
ABSURD = [
    ("fig4", "reward_space.n=1000000000", "reward_space.n"),
    ("fig4", "iterations=10000000", "iterations"),
    ("fig4", "max_candidates=100000000", "max_candidates"),
    ("fig4", "env.height=100000", "env.height"),
    ("fig6", "env.horizon=100000", "env.horizon"),
    ("fig6", "robot.beta0_grid.num=100000000", "robot.beta0_grid.num"),
    ("fig2", "optimizer.pool_thetas=100000000", "optimizer.pool_thetas"),
    ("fig6_adaptive", "n_sequences=100000000", "n_sequences"),
    ("fig4_kinds", "reward_space.n=100000000", "reward_space.n"),
    ("fig5", "robot.beta0_grid.num=100000000", "robot.beta0_grid.num"),
    ("fig6_scenes", "generator.n_scenes=10000000", "generator.n_scenes"),
    ("linear_domain", "queries=100000000", "queries"),
]
# In a real subprocess, one size per pipeline: the exit code and the single line come from
# the framework's entry, the same for every key (each key is refused in process above).
ABSURD_COMMANDS = [case for index, case in enumerate(ABSURD)
                   if case[0] not in {name for name, _, _ in ABSURD[:index]}]


def validated(name: str, *overrides: str):
    module = importlib.import_module(f"pipelines.{name}")
    return module, module.validate(next(iter(job_configs(CONF_DIR, name, list(overrides)))))


@pytest.mark.parametrize("name", PIPELINES)
def test_the_papers_and_the_smoke_sizes_pass_the_estimate(name):
    module, paper = validated(name)
    _, smoke = validated(name, f"experiment={name}_smoke")
    for config in (paper, smoke):
        needed = check_resources(config, module.estimate, paper)
        assert needed.memory > 0 and needed.work > 0
        assert all(isinstance(key, str) for key in needed.keys)
    # the estimate grows with the run: the smoke preset is smaller than the paper
    assert module.estimate(smoke).work <= module.estimate(paper).work


@pytest.mark.parametrize(("name", "override", "key"), ABSURD)
def test_an_absurd_size_is_refused_in_process_naming_its_key(name, override, key):
    module, paper = validated(name)
    _, config = validated(name, override)
    with pytest.raises(ConfigError, match=rf"^{key}: the run would need .*; allowed: a smaller "
                                          rf"{key}, or allow_large=true to run it anyway$"):
        check_resources(config, module.estimate, paper)
    _, meant = validated(name, override, "allow_large=true")
    assert check_resources(meant, module.estimate, paper).work > 0  # the override runs it


def test_the_bounds_memory_work_and_size_each_stop_a_run():
    _, paper = validated("fig4")
    small = Resources(memory=1.0, work=1.0, keys=("iterations",))

    def estimate(memory, work):
        return lambda config: small if config is paper else Resources(memory, work,
                                                                        ("iterations",))

    check_resources(paper, estimate(1.0, 1.0), paper)
    with pytest.raises(ConfigError, match="of memory, more than the"):
        check_resources(paper.model_copy(), estimate(1e18, 1.0), paper)
    with pytest.raises(ConfigError, match=rf"x the work of the paper's sizes \(bound "
                                          rf"{WORK_BOUND:g} x\)"):
        check_resources(paper.model_copy(), estimate(1.0, 2 * WORK_BOUND), paper)
    _, long = validated("fig4", f"iterations={int(paper.iterations * WORK_BOUND * 2)}")
    with pytest.raises(ConfigError, match="iterations at 2e\\+03 x the paper's"):
        check_resources(long, lambda config: small, paper)


def test_the_key_to_lower_is_the_one_that_grew_most():
    _, paper = validated("fig4")
    _, config = validated("fig4", "iterations=20", "reward_space.n=3000")
    assert key_to_lower(config, paper, ("reward_space.n", "iterations")) == "reward_space.n"
    assert key_to_lower(config, paper, ("iterations", "max_candidates")) == "iterations"


@pytest.mark.slow
@pytest.mark.parametrize(("name", "override", "key"), ABSURD_COMMANDS)
def test_an_absurd_size_exits_2_with_one_line_before_any_work(name, override, key, tmp_path):
    done = subprocess.run([sys.executable, "-m", f"pipelines.{name}", override,
                           f"paths.outputs={tmp_path}"], capture_output=True, text=True,
                          cwd=ROOT, timeout=120)
    assert done.returncode == 2, done.stderr[-2000:]
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {key}: the run would need")
    assert not any(tmp_path.iterdir())  # nothing written


@pytest.mark.parametrize(("name", "override", "key"), [
    ("fig5", "human.beta_correction=-1", "human.beta_correction: got -1.0; allowed: a beta >= 0"),
    ("fig6", "human.beta_correction=-1", "human.beta_correction: got -1.0; allowed: a beta >= 0"),
    ("fig4", "soft.beta=1e300", "soft.beta: got 1e\\+300; allowed: a number <= 10000"),
    ("fig6", "robot.beta0_grid.stop=1e308",
     "robot.beta0_grid.stop: got 1e\\+308; allowed: a number <= 10000"),
    ("fig6", "human.beta0_star=[1e6]",
     "human.beta0_star\\[0\\]: got 1000000.0; allowed: a number <= 10000"),
    ("fig4_kinds", "beta=nan", "beta: got nan"),
])
def test_every_beta_of_the_configs_follows_one_rule(name, override, key):
    module = importlib.import_module(f"pipelines.{name}")
    with pytest.raises(ConfigError, match=f"^{key}"):
        module.validate(next(iter(job_configs(CONF_DIR, name, [override]))))
    if "-1" in override:  # an anti-rational human, on purpose
        module.validate(next(iter(job_configs(CONF_DIR, name, [override,
                                                               "allow_negative_beta=true"]))))


# --- every key that sizes work is bounded: the sizes derive from the schemas ------------------


def _scalar_keys(node, prefix: str = ""):
    """(dotted key, value) of every number of a config dump (not inside lists, not flags)."""
    if isinstance(node, dict):
        for name, value in node.items():
            yield from _scalar_keys(value, f"{prefix}.{name}" if prefix else name)
    elif isinstance(node, int | float) and not isinstance(node, bool):
        yield prefix, node


def _is_a_size(key: str, value) -> bool:
    return isinstance(value, int) and key not in NOT_SIZES


@pytest.mark.parametrize("name", PIPELINES)
def test_every_key_at_1000_x_plus_1_its_paper_value_is_refused(name):
    """Each scalar key of the schema at 1000 x + 1 its paper value (1000 x + 1 of 1 for a
    zero): refused, by the schema's own range or by the resource check, within 10 s; or no
    size (a float, or a key of NOT_SIZES), which may pass."""
    module, paper = validated(name)
    refused, passed = [], []
    values = dict(_scalar_keys(paper.model_dump(mode="json", by_alias=True)))
    for key, value in values.items():
        if key in ("n_jobs",) or key.startswith("paths."):
            continue
        large = max(abs(value), 1) * 1000 + 1
        large = int(large) if isinstance(value, int) else float(large)
        started = time.monotonic()
        try:
            check_resources(validated(name, f"{key}={large}")[1], module.estimate, paper)
        except ConfigError as error:
            refused.append(key)
            assert "\n" not in str(error)
        else:
            passed.append(key)
        assert time.monotonic() - started < 10, f"{key}={large} took more than 10 s"
    sizes = [key for key in passed if _is_a_size(key, values[key])]
    assert not sizes, f"{name}: sizes accepted at 1000 x + 1: {sizes}"
    assert refused  # the scan reached the sizes


@pytest.mark.parametrize(("name", "override", "key"), [
    ("beta_per_kind", "experiment=beta_per_kind_smoke kinds.demonstration.choices=200000",
     "kinds.demonstration.choices"),  # the review's command: 1.43 GiB, within the memory
    ("fig3", "env.n_pairs=10001", "env.n_pairs"),
    ("fig4", "soft.max_candidates=12001", "soft.max_candidates"),
    ("fig4_kinds", "grounding.segment_length=4001", "grounding.segment_length"),
    ("fig5", "ground_truths_per_task=25001", "ground_truths_per_task"),
    ("appendix_a", "epsilon_grid.log_points=12001", "epsilon_grid.log_points"),
    ("linear_domain", "teacher_max_batches=100000001", "teacher_max_batches"),
])
def test_a_size_no_estimate_names_is_refused_naming_its_key(name, override, key):
    module, paper = validated(name)
    assert key not in module.estimate(paper).keys  # bounded through the schema, not the list
    overrides = override.split()
    with pytest.raises(ConfigError, match=rf"^{key}: the run would need {key} at .* x the "
                                          rf"paper's .*; allowed: a smaller {key}, or "
                                          r"allow_large=true to run it anyway$"):
        check_resources(validated(name, *overrides)[1], module.estimate, paper)
    check_resources(validated(name, *overrides, "allow_large=true")[1], module.estimate, paper)


def test_every_key_that_is_no_size_says_why_and_exists():
    keys = {key for name in PIPELINES
            for key, _ in _scalar_keys(validated(name)[1].model_dump(mode="json"))}
    assert set(NOT_SIZES) <= keys | {"n_jobs"}
    assert all(reason.strip() for reason in NOT_SIZES.values())


def test_the_schema_sizes_of_every_group_option_pass_with_the_paper():
    """No option of a group is refused with the paper's other keys (a size of an option the
    paper config does not use is not compared with a missing value)."""
    from pipelines.framework.overrides import _compose

    for name in PIPELINES:
        module, paper = validated(name)
        choices = _compose(CONF_DIR, name, with_hydra=True).hydra.runtime.choices
        for group in choices:
            if group.startswith("hydra") or group == "experiment":
                continue
            for option in sorted(path.stem for path in (CONF_DIR / group).glob("*.yaml")):
                try:
                    _, config = validated(name, f"{group}={option}")
                except ConfigError:
                    continue  # an option this pipeline does not take
                check_resources(config, module.estimate, paper)


def test_a_sweep_reports_its_total_before_validating_and_then_its_progress(monkeypatch, capsys):
    from pipelines import fig3
    from pipelines.framework import resources

    seen = []
    validate = fig3.validate

    def noting(cfg):
        seen.append(capsys.readouterr().err)  # what was printed before this job's validation
        return validate(cfg)

    monkeypatch.setattr(fig3, "validate", noting)
    monkeypatch.setattr(resources, "PROGRESS_SECONDS", 0.0)  # a line after every job
    monkeypatch.setattr(resources, "REPORTED_SWEEP", 2)  # 3 jobs is a large sweep here
    resources.check_jobs(CONF_DIR, "fig3", ["-m", "seed=range(0,3)", "paths.outputs=unused"],
                          lambda: fig3)
    assert "validating the 3 jobs of the sweep" in seen[0]
    printed = "".join(seen[1:]) + capsys.readouterr().err
    assert [f"validated {done} of 3 jobs" in printed for done in (1, 2, 3)] == [True] * 3


def test_a_sweep_with_one_absurd_job_stops_before_any_job_runs(monkeypatch, capsys):
    from pipelines import beta_per_kind
    from pipelines.framework import resources

    monkeypatch.setattr(resources, "REPORTED_SWEEP", 1)
    with pytest.raises(ConfigError, match="^kinds.demonstration.choices: the run would need"):
        resources.check_jobs(CONF_DIR, "beta_per_kind",
                              ["-m", "kinds.demonstration.choices=20,200000",
                               "paths.outputs=unused"], lambda: beta_per_kind)
    assert "validating the 2 jobs of the sweep" in capsys.readouterr().err


def test_a_small_sweep_is_validated_quietly(capsys):
    from pipelines import fig3
    from pipelines.framework import resources

    resources.check_jobs(CONF_DIR, "fig3", ["-m", "seed=0,1", "paths.outputs=unused"],
                          lambda: fig3)
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("name", PIPELINES)
def test_every_integer_key_inside_a_list_at_1000_x_plus_1_is_refused(name):
    """Sizes inside lists (``choice_sets.0.count``): each at 1000 x + 1 its paper value is
    refused, naming that key or the estimate's, in one line, within 10 s."""
    from pipelines.framework.resources import _field, schema_sizes

    module, paper = validated(name)
    items = {key: value for key, value in schema_sizes(paper).items() if _field(key) != key}
    if name == "appendix_a":  # its choice sets are a list, each with its count
        assert "choice_sets.0.count" in items
    for key, value in items.items():
        started = time.monotonic()
        with pytest.raises(ConfigError) as refusal:
            check_resources(validated(name, f"{key}={max(abs(value), 1) * 1000 + 1}")[1],
                            module.estimate, paper)
        assert "\n" not in str(refusal.value)
        assert time.monotonic() - started < 10, f"{key} took more than 10 s"
