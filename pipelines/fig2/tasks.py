"""Figure 2's run: the arm scenes, their trajectory pools (cached on disk, built in joblib
workers), the study's stages, and its tables (see the package docstring)."""

from __future__ import annotations

import hashlib
import json
import logging
from pathlib import Path

import numpy as np
from hydra.utils import instantiate

from pipelines.fig2.config import FIGURE, Config
from pipelines.fig2.scenes import make_study
from pipelines.fig2.study import STAGES, Study, run_stages, search_true_theta
from pipelines.framework import ConfigError, lazy
from pipelines.framework.runner import task_pool
from pipelines.groups import build_reward_space
from rrc import metrics
from rrc.envs.arm import planning
from rrc.envs.arm.features import FEATURE_NAMES, ArmEnvironment, end_effector_paths

joblib = lazy("joblib")
pd = lazy("pandas")

__all__ = ["FIGURE", "run", "split_jobs"]  # FIGURE: run_tasks' cache folder of this module

ROLES = ("training", "test")
POOL_FORMAT = 2  # part of the cache key: bump when the optimizer changes what a pool holds
GEOMETRY_KEYS = ("table_height", "human_position", "human_axis", "start", "goal")

log = logging.getLogger(__name__)


def environment_specs(config: Config) -> dict[str, dict]:
    """The environments of the config as plain dicts (with their ``role``, the section of
    ``environments`` they sit in), training then test, in config order, keyed by name."""
    sections = {"training": config.environments.training, "test": config.environments.test}
    return {name: {**scene.node(), "role": role} for role in ROLES
            for name, scene in sections[role].items()}


def build_environments(config: Config) -> tuple[list[ArmEnvironment], tuple[int, ...],
                                                 tuple[int, ...]]:
    """The environments (``instantiate`` of each scene, named by its key) and the indices of
    the training and the test ones."""
    specs = environment_specs(config)
    environments = [
        instantiate({key: spec[key] for key in ("_target_", *GEOMETRY_KEYS)}, name=name)
        for name, spec in specs.items()
    ]
    roles = [spec["role"] for spec in specs.values()]
    training = tuple(i for i, role in enumerate(roles) if role == "training")
    test = tuple(i for i, role in enumerate(roles) if role == "test")
    return environments, training, test


def optimizer_settings(config: Config) -> dict:
    return config.optimizer.model_dump()


def pool_key(spec: dict, settings: dict) -> str:
    """Hash of what determines a pool: the environment (not its role) and the optimizer."""
    geometry = {key: spec[key] for key in GEOMETRY_KEYS}
    text = json.dumps({"environment": geometry, "optimizer": settings, "format": POOL_FORMAT},
                      sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def _optimize_chunk(environment, thetas, initials, max_iterations) -> planning.TrajectoryPool:
    return planning.optimize_for_thetas(environment, thetas, initials,
                                        max_iterations=max_iterations)


def _initials(environment: ArmEnvironment, settings: dict) -> np.ndarray:
    detours = np.array(settings["detours"], dtype=float).reshape(-1, 7)
    return planning.initial_trajectories(environment, settings["n_waypoints"], detours)


def cached_pool(path: Path) -> planning.TrajectoryPool | None:
    """The verified pool cached at ``path``; None when there is none or it is corrupt (then it
    is logged as one line naming the file, and deleted, so that it is optimized again)."""
    if not path.exists():
        return None
    try:
        return planning.load_pool(path)
    except planning.CorruptPoolError as error:
        log.warning("discarding cache entry %s; recomputing it", error)
        path.unlink(missing_ok=True)
        return None


def build_pools(config: Config,
                environments: list[ArmEnvironment]) -> list[planning.TrajectoryPool]:
    """The pool of every environment, from the cache or optimized in joblib workers."""
    settings = optimizer_settings(config)
    specs = list(environment_specs(config).values())
    cache = Path(config.paths.outputs) / "cache" / "arm"
    paths = [cache / f"{pool_key(spec, settings)}.npz" for spec in specs]
    missing = [i for i, path in enumerate(paths) if cached_pool(path) is None]
    thetas = planning.pool_design(settings["pool_thetas"])
    tasks = [(i, theta) for i in missing for theta in thetas]
    log.info("arm pools: %d cached, %d to optimize (%d optimizations)", len(paths) - len(missing),
             len(missing), len(tasks) * (1 + len(settings["detours"])))
    optimize = joblib.delayed(_optimize_chunk)
    with task_pool():  # the workers that then run the tasks
        chunks = joblib.Parallel(n_jobs=config.n_jobs)(
            optimize(environments[i], theta, _initials(environments[i], settings),
                     settings["max_iterations"])
            for i, theta in tasks
        )
    for i in missing:
        initials = _initials(environments[i], settings)
        parts = [chunk for (j, _), chunk in zip(tasks, chunks, strict=True) if j == i]
        pool = planning.merge_pools([planning.unoptimized_pool(environments[i], initials), *parts],
                                    settings["feature_tolerance"])
        planning.check_pool(pool, environments[i])
        planning.save_pool(pool, paths[i])
    return [planning.load_pool(path) for path in paths]


def build_study(config: Config, pools, training, test) -> Study:
    """The study of the pools; ``make_study`` normalizes the proxy (D-4), as the scene search."""
    thetas = build_reward_space(config)
    return make_study(thetas, pools, training, test, np.array(config.proxy, dtype=float))


# --- tables --------------------------------------------------------------------------------------

def stage_tables(study: Study, result, names: list[str]) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Per stage and environment, the distinct trajectories the feasible thetas plan."""
    true_index = result.true_index
    true_theta = study.thetas[true_index]
    roles = {e: "training" for e in study.training} | {e: "test" for e in study.test}
    summary, detail = [], []
    for stage in STAGES:
        mask = result.masks[stage]
        for e, name in enumerate(names):
            features = study.pool_features[e]
            true_trajectory = study.choices[e, true_index]
            planned, counts = np.unique(study.choices[e, mask], return_counts=True)
            regrets = metrics.regret(-true_theta, features[planned], features[true_trajectory])
            summary.append({
                "stage": stage, "environment": name, "role": roles[e],
                "feasible_count": int(mask.sum()), "n_distinct_trajectories": len(planned),
                "true_trajectory_share": float(counts[planned == true_trajectory].sum()
                                               / max(mask.sum(), 1)),
                "max_regret": float(regrets.max(initial=0.0)),
                "mean_regret": float(counts @ regrets / max(counts.sum(), 1)),
            })
            for trajectory, count, regret in zip(planned, counts, regrets, strict=True):
                detail.append({
                    "stage": stage, "environment": name, "role": roles[e],
                    "trajectory": int(trajectory), "n_thetas": int(count),
                    "regret": float(regret), "is_true": bool(trajectory == true_trajectory),
                    **dict(zip(FEATURE_NAMES, features[trajectory].tolist(), strict=True)),
                })
    return pd.DataFrame(summary), pd.DataFrame(detail)


def query_table(study: Study, result, names: list[str]) -> pd.DataFrame:
    """What each feedback showed: the proxy's (and theta*'s) trajectories in the training
    environments, the nominal and the improvement, the compared pair."""
    proxy_choices = study.proxy_choices()
    rows = []
    for e in study.training:
        rows.append({"stage": "proxy", "environment": names[e], "trajectory": int(proxy_choices[e]),
                     "shown_as": "proxy", "score": np.nan})
        rows.append({"stage": "proxy", "environment": names[e],
                     "trajectory": int(study.choices[e, result.true_index]), "shown_as": "true",
                     "score": np.nan})
    # each query's score column: the number of thetas it was expected (improvement) or, at
    # worst, (comparison) to keep, minus its volume-removal score
    (improvement, comparison), (improvement_score, comparison_score) = (result.feedback,
                                                                        result.scores)
    improved, nominal = improvement.shown
    for trajectory, shown_as in ((nominal, "nominal"), (improved, "improved")):
        rows.append({"stage": "improvement", "environment": names[improvement.source],
                     "trajectory": trajectory, "shown_as": shown_as, "score": -improvement_score})
    preferred = comparison.shown[comparison.answer]
    for trajectory in comparison.shown:
        rows.append({"stage": "comparison", "environment": names[comparison.source],
                     "trajectory": trajectory,
                     "shown_as": "preferred" if trajectory == preferred else "rejected",
                     "score": -comparison_score})
    table = pd.DataFrame(rows)
    features = np.stack([study.pool_features[names.index(row.environment)][row.trajectory]
                         for row in table.itertuples()])
    return table.assign(**{name: features[:, i] for i, name in enumerate(FEATURE_NAMES)})


def octant_table(study: Study, result) -> pd.DataFrame:
    table = pd.DataFrame(study.thetas, columns=[f"theta_{name}" for name in FEATURE_NAMES])
    table.insert(0, "theta", np.arange(len(study.thetas)))
    for stage in STAGES:
        table[f"feasible_{stage}"] = result.masks[stage]
    table["is_true"] = table["theta"] == result.true_index
    return table


def path_table(pools, names: list[str], wanted: pd.DataFrame) -> pd.DataFrame:
    """End-effector paths of the (environment, trajectory) pairs in ``wanted``."""
    frames = []
    for name, group in wanted.groupby("environment", sort=False):
        e = names.index(name)
        trajectories = np.unique(group["trajectory"].to_numpy(dtype=int))
        positions = end_effector_paths(pools[e].trajectories[trajectories])  # [traj, waypoint, 3]
        n_waypoints = positions.shape[1]
        frames.append(pd.DataFrame({
            "environment": name,
            "trajectory": np.repeat(trajectories, n_waypoints),
            "waypoint": np.tile(np.arange(n_waypoints), len(trajectories)),
            "x": positions[..., 0].ravel(), "y": positions[..., 1].ravel(),
            "z": positions[..., 2].ravel(),
        }))
    return pd.concat(frames, ignore_index=True)


def environment_table(config: Config) -> pd.DataFrame:
    rows = []
    for name, spec in environment_specs(config).items():
        axis = np.array(spec["human_axis"], dtype=float)
        axis = axis / np.linalg.norm(axis)
        rows.append({"environment": name, "role": spec["role"],
                     "table_height": float(spec["table_height"]),
                     **{f"human_{c}": float(v) for c, v in zip("xyz", spec["human_position"],
                                                               strict=True)},
                     **{f"axis_{c}": float(v) for c, v in zip("xyz", axis, strict=True)}})
    return pd.DataFrame(rows)


def pool_table(study: Study, pools, names: list[str]) -> pd.DataFrame:
    """Per environment: the pool's size, its distinct optimized trajectories (the rest are the
    initializations) and how many of its trajectories some theta plans."""
    optimized = [int((~np.isnan(pool.source_thetas).all(axis=1)).sum()) for pool in pools]
    return pd.DataFrame({
        "environment": names,
        "pool_size": [len(pool) for pool in pools],
        "optimized_distinct": optimized,
        "planned_by_some_theta": [len(np.unique(row)) for row in study.choices],
    })


def search_table(search) -> pd.DataFrame:
    table = pd.DataFrame(search.candidates)
    table["chosen"] = table["theta_index"] == search.true_index
    table["search_passed"] = search.passed
    return table


def run(config: Config) -> dict[str, pd.DataFrame]:
    environments, training, test = build_environments(config)
    names = [environment.name for environment in environments]
    pools = build_pools(config, environments)
    study = build_study(config, pools, training, test)
    search = search_true_theta(study)
    if search.true_index < 0:
        # found only once the pools are planned: the octant is too coarse for the proxy
        count = config.reward_space.n
        raise ConfigError(f"reward_space.n: got {count}, and no theta of it plans the "
                          "proxy's trajectories (F_proxy is empty); allowed: a finer octant "
                          "(the paper's 1371)")
    result = run_stages(study, search.true_index)
    results, trajectories = stage_tables(study, result, names)
    queries = query_table(study, result, names)
    wanted = pd.concat([trajectories[["environment", "trajectory"]],
                        queries[["environment", "trajectory"]]])
    return {
        "results": results, "trajectories": trajectories, "queries": queries,
        "octant": octant_table(study, result), "paths": path_table(pools, names, wanted),
        "environments": environment_table(config), "search": search_table(search),
        "pools": pool_table(study, pools, names),
    }


def split_jobs(tables: dict[str, pd.DataFrame]) -> list[tuple[str, dict[str, pd.DataFrame]]]:
    """One ``(label, tables)`` per job of a merged multirun (tables with a ``job`` column, see
    ``pipelines.aggregate``), or the single run as it is."""
    if "job" not in tables["results"].columns:
        return [("", tables)]
    jobs = tables["results"]["job"].drop_duplicates().tolist()
    return [(f"job {job}: ", {name: table[table["job"] == job].reset_index(drop=True)
                              for name, table in tables.items()}) for job in jobs]
