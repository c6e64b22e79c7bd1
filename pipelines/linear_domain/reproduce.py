"""INQUIRE's learner on INQUIRE's own draws: its agents' runs in sequence, as ``run`` makes them.

``python -m pipelines.linear_domain.reproduce no-demos 10 20`` prints, per run of INQUIRE's
reward, the distance after each query (INQUIRE's ``dist_mat``), then the mean and standard
error at the reported queries (D-37). Unlike the pipeline's ``inquire_*`` methods, whose runs
are independent tasks on the samples rrc's methods see, this follows INQUIRE's generators
exactly: one ``RandomState(0)`` for the initial samples of every run and one for the agent, the
runs in sequence, a binary answer's fresh set drawn from the agent's stream before the restarts.
With the optimal teacher and INQUIRE's (pairwise) reading it is INQUIRE's ``corl22.py`` for this
domain, its learner vectorised.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from pipelines.linear_domain.domain import (
    LinearTeacher,
    distance,
    initial_weight_samples,
    sample_trajectories,
    true_reward,
)
from pipelines.linear_domain.inquire_learner import MODALITIES, InquireLearner

AGENTS = {"no-demos": MODALITIES, "pref-only": ("comparison",),
          "corr-only": ("correction",), "binary-only": ("binary",)}
REPORTED = (1, 2, 5, 10, 15, 20)


def inquire_runs(agent: str, runs: int = 10, queries: int = 20, samples: int = 1000,
                 weight_samples: int = 100, beta: float = 20.0, reading: str = "pairwise"):
    """Yield ``(run, cpu_s, kinds, distances[query + 1])`` for INQUIRE's ``runs`` in order."""
    if agent not in AGENTS:
        raise ValueError(f"agent: got {agent!r}; allowed: {', '.join(AGENTS)}")
    reward = true_reward()
    teacher = LinearTeacher(reward, n_samples=samples)
    init_w_rand, agent_rand = np.random.RandomState(0), np.random.RandomState(0)

    def fresh(rng):
        return sample_trajectories(samples, rng)

    for run in range(runs):
        cpu = time.process_time()
        learner = InquireLearner(initial_weight_samples(weight_samples, init_w_rand), beta,
                                 AGENTS[agent], reading)
        distances, kinds = [float(distance(learner.estimate(), reward))], []
        for _ in range(queries):
            sample = sample_trajectories(samples, agent_rand)
            query = learner.query(sample)
            kinds.append(query.modality)
            shown = sample[query.shown[0]]
            if query.modality == "comparison":
                pair = sample[list(query.shown)]
                best = teacher.preference(pair)
                learner.record_preference(pair[best], pair[1 - best])
            elif query.modality == "binary":
                learner.record_binary(shown, teacher.binary(shown))
            else:
                corrected = teacher.correction(shown)
                if corrected is not None:
                    learner.record_correction(corrected, shown, sample)
            learner.update(agent_rand, fresh)
            distances.append(float(distance(learner.estimate(), reward)))
        yield run, time.process_time() - cpu, kinds, np.array(distances)


def main(argv: list[str]) -> None:
    agent, runs, queries = argv[0], int(argv[1]), int(argv[2])
    table = []
    for run, cpu, kinds, distances in inquire_runs(agent, runs, queries):
        table.append(distances)
        letters = "".join({"comparison": "p", "correction": "c", "binary": "b"}[k] for k in kinds)
        print(f"run {run}: {cpu:.1f} CPU s, {letters}, "
              + " ".join(f"{d:.3f}" for d in distances), flush=True)
    table = np.array(table)
    se = table.std(axis=0, ddof=1) / np.sqrt(len(table)) if len(table) > 1 else table[0] * np.nan
    print(" ".join(f"q{q} {table[:, q].mean():.3f} +/- {se[q]:.3f}" for q in REPORTED
                   if q <= queries))


if __name__ == "__main__":
    main(sys.argv[1:])
