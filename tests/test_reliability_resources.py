"""The resource estimate before work: absurd sizes stop with one line, the paper's sizes run."""

from __future__ import annotations

import importlib
import subprocess
import sys
from pathlib import Path

import pytest

from pipelines._overrides import job_configs
from pipelines._resources import WORK_BOUND, Resources, check_resources, key_to_lower
from pipelines._validation import CONF_DIR, ConfigError

ROOT = Path(__file__).resolve().parents[1]
PIPELINES = ("appendix_a", "beta_per_kind", "fig2", "fig3", "fig4", "fig4_kinds", "fig5",
             "fig6", "fig6_adaptive", "fig6_scenes", "linear_domain")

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
