"""Search the placements of Figure 2's table and human: ``python -m pipelines.fig2.scene_search``.

Not part of ``make reproduce``: it is how the scenes in ``conf/env/arm/`` were chosen, and reruns
with the same arguments give the same scenes. It reads the Figure 2 config (``conf/fig2.yaml``
with any ``key=value`` overrides given after the options: the environments' roles, axes, start
and goal, the optimizer, the proxy), runs ``pipelines.fig2.scenes.search_scenes`` with the
placement boxes below and writes into ``--out`` (default ``<paths.outputs>/scene_search``):

- ``arm/<environment>.yaml``: the chosen scenes, in the format of ``conf/env/arm/`` (copy them there
  to adopt them);
- ``candidates.csv`` (the sampled placements), ``screen.csv`` (every scene set and pool size
  screened, with the criteria), ``robustness.csv`` (the finalists unperturbed and perturbed, at
  every pool size), ``finalists.csv``;
- ``summary.md``: the robustness table of the chosen scene set, also printed.

The scenes of the config are candidate 0 of every environment, so a run on the committed
scenes checks them against fresh samples: it returns them again as long as none does better
(the seed-0 run on the previous, hand-picked scenes chose the committed ones, and a seed-0 run
on the committed ones returns them).

The criteria are the claims of ``pipelines/fig2`` plus a large enough F_proxy, at every pool
size of ``--pool-sizes`` and under ``--perturbations`` random moves of up to ``--perturbation``
metres of every placement (``pipelines/fig2/scenes.py`` documents them). A few minutes on two
cores at the defaults.

Example: ``python -m pipelines.fig2.scene_search --seed 0 --n-jobs 2``.
"""

from __future__ import annotations

import os

# Thousands of small L-BFGS-B runs: one BLAS thread per process (workers inherit it). Set before
# numpy loads; a multi-threaded BLAS makes each run many times slower on a busy machine.
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import joblib  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from pipelines import fig2  # noqa: E402
from pipelines.fig2 import tasks as fig2_tasks  # noqa: E402
from pipelines.fig2.scenes import (  # noqa: E402
    CRITERIA,
    OptimizerSettings,
    PlacementBox,
    SearchSettings,
    search_scenes,
)
from pipelines.framework import CONF_DIR, ConfigError, write_csv_atomic, write_text_atomic  # noqa: E402  # noqa: E402
from pipelines.framework.files import refused_writes_exit  # noqa: E402

# Where each environment's table and human may be placed, in metres in the robot's base frame
# (x forward, z up; the end effector sweeps from (0.33, -0.51, 0.26) to (0.33, 0.51, 0.26)).
# The coordinate along a human's axis is fixed (it changes nothing); the boxes keep the meaning
# of each environment's name.
TABLE = (-0.30, 0.15)
PLACEMENT_BOXES = {
    # body (vertical axis) off to the robot's right
    "train_human_aside": PlacementBox(TABLE, (0.2, -1.3, 0.0), (1.0, -0.6, 0.0)),
    # arm (axis along y) reaching across in front, above the motion
    "train_arm_above": PlacementBox(TABLE, (0.3, 0.0, 0.5), (1.6, 0.0, 1.0)),
    # body in front of the robot, in the way of the direct motion
    "test_body_front": PlacementBox(TABLE, (0.5, -0.35, 0.0), (1.0, 0.35, 0.0)),
    # arm reaching across low, near the direct motion
    "test_arm_low": PlacementBox(TABLE, (0.3, 0.0, 0.05), (0.9, 0.0, 0.45)),
}


def parse_arguments(argv=None) -> argparse.Namespace:
    defaults = SearchSettings()
    parser = argparse.ArgumentParser(
        prog="python -m pipelines.fig2.scene_search",
        description="Seeded search of Figure 2's scenes (see the module docstring).")
    parser.add_argument("--seed", type=int, default=0, help="root of every random draw")
    parser.add_argument("--candidates", type=int, default=defaults.n_candidates,
                        help="placements per environment, the incumbent included")
    parser.add_argument("--pool-sizes", type=int, nargs="+", default=list(defaults.pool_sizes),
                        help="optimizer.pool_thetas values the story must hold for")
    parser.add_argument("--finalists", type=int, default=defaults.n_finalists)
    parser.add_argument("--screen-perturbations", type=int,
                        default=defaults.n_screen_perturbations,
                        help="perturbed copies of every placement in the screen")
    parser.add_argument("--perturbations", type=int, default=defaults.n_perturbations,
                        help="further perturbed copies of every finalist")
    parser.add_argument("--perturbation", type=float, default=defaults.perturbation,
                        help="largest move of a placement coordinate, metres")
    parser.add_argument("--min-proxy-fraction", type=float,
                        default=defaults.min_proxy_fraction,
                        help="smallest F_proxy allowed, as a fraction of the thetas")
    parser.add_argument("--n-jobs", type=int, default=2, help="joblib workers")
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default <paths.outputs>/scene_search)")
    parser.add_argument("overrides", nargs="*", help="key=value overrides of conf/fig2.yaml")
    return parser.parse_args(argv)


def compose_fig2(overrides) -> object:
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose("fig2", overrides=list(overrides))


def optimizer_from_config(config) -> OptimizerSettings:
    settings = fig2_tasks.optimizer_settings(config)
    return OptimizerSettings(
        n_waypoints=int(settings["n_waypoints"]), max_iterations=int(settings["max_iterations"]),
        feature_tolerance=float(settings["feature_tolerance"]),
        detours=np.array(settings["detours"], dtype=float).reshape(-1, 7))


def joblib_map(n_jobs: int):
    def parallel_map(function, arguments):
        if n_jobs == 1:
            return [function(*args) for args in arguments]
        return joblib.Parallel(n_jobs=n_jobs)(joblib.delayed(function)(*args)
                                              for args in arguments)
    return parallel_map


def scene_yaml(environment, seed: int) -> str:
    """One environment in the format of ``conf/env/arm/`` (its role is where fig2.yaml puts it)."""
    def vector(values):
        return "[" + ", ".join(f"{float(v):.10g}" for v in values) + "]"

    return (f"# {environment.name}: chosen by `python -m pipelines.fig2.scene_search --seed "
            f"{seed}`.\n"
            f"_target_: rrc.envs.arm.features.ArmEnvironment\n"
            f"name: {environment.name}\n"
            f"table_height: {float(environment.table_height):.10g}\n"
            f"human_position: {vector(np.round(environment.human_position, 6))}\n"
            f"human_axis: {vector(environment.human_axis)}\n"
            f"start: {vector(environment.start)}\n"
            f"goal: {vector(environment.goal)}\n")


def markdown(table: pd.DataFrame) -> str:
    """A markdown table; booleans as yes/NO, floats with 3 decimals."""
    def cell(value):
        if isinstance(value, bool | np.bool_):
            return "yes" if value else "NO"
        if isinstance(value, float | np.floating):
            return f"{value:.3f}"
        return str(value)

    lines = ["| " + " | ".join(table.columns) + " |", "|" + "---|" * len(table.columns)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |"
              for row in table.itertuples(index=False)]
    return "\n".join(lines)


def summary_table(robustness: pd.DataFrame, finalists: pd.DataFrame) -> str:
    """The chosen finalist's criteria per perturbation (0: none) and pool size."""
    chosen = int(finalists.loc[finalists["chosen"], "finalist"].iloc[0])
    rows = robustness[robustness["finalist"] == chosen]
    columns = ["perturbation", "pool_size", "proxy_count", "improvement_count",
               "comparison_count", *CRITERIA, "passed"]
    return markdown(rows[columns])


def main(argv=None) -> int:
    arguments = parse_arguments(argv)
    try:
        config = fig2.validate(compose_fig2(arguments.overrides))
        settings = SearchSettings(
            n_candidates=arguments.candidates, pool_sizes=tuple(arguments.pool_sizes),
            n_finalists=arguments.finalists,
            n_screen_perturbations=arguments.screen_perturbations,
            n_perturbations=arguments.perturbations, perturbation=arguments.perturbation,
            min_proxy_fraction=arguments.min_proxy_fraction,
            n_thetas=config.reward_space.n)
        environments, training, test = fig2_tasks.build_environments(config)
        missing = [env.name for env in environments if env.name not in PLACEMENT_BOXES]
        if missing:
            raise ConfigError(f"environments: no placement box for {missing}; allowed: "
                              f"{sorted(PLACEMENT_BOXES)}")
    except (ConfigError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    out = arguments.out or Path(config.paths.outputs) / "scene_search"
    with refused_writes_exit():  # a folder that cannot be made stops it before the search
        (out / "arm").mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    search = search_scenes(
        environments, [PLACEMENT_BOXES[env.name] for env in environments], training, test,
        np.array(config.proxy, dtype=float), optimizer_from_config(config), settings,
        np.random.default_rng(arguments.seed), parallel_map=joblib_map(arguments.n_jobs))
    elapsed = time.perf_counter() - started
    tables = {name: pd.DataFrame(getattr(search, name))
              for name in ("candidates", "screen", "robustness", "finalists")}
    summary = (f"scene search, seed {arguments.seed}: chosen finalist passed everywhere: "
               f"{search.passed} ({elapsed:.0f} s)\n\n"
               + markdown(tables["finalists"]) + "\n\n"
               + summary_table(tables["robustness"], tables["finalists"]) + "\n")
    print(summary)  # first: a refused write below does not lose the search's outcome
    with refused_writes_exit():  # each file whole or not at all (a temporary file renamed)
        for environment in search.environments:
            write_text_atomic(scene_yaml(environment, arguments.seed),
                              out / "arm" / f"{environment.name}.yaml")
        for name, table in tables.items():
            write_csv_atomic(table, out / f"{name}.csv")
        write_text_atomic(summary, out / "summary.md")
    print(f"scenes written to {out / 'arm'}")
    return 0 if search.passed else 1


if __name__ == "__main__":
    sys.exit(main())
