"""Eight reward features: a sampled reward space, a particle belief, feedback of mixed kinds.

The robot knows 40 trajectories (features in R^8). At each step it asks the query of largest
information gain among four kinds: every comparison of two trajectories, a demonstration, a
correction of its current trajectory (the 5 trajectories nearest to it) and whether to switch it
off halfway. A fixed grid of 500 sampled rewards is compared with a particle belief of 500
particles that resamples and moves as it concentrates: the angle between the posterior mean and
the true reward, averaged over 3 true rewards.
"""

import numpy as np

import rrc

FEATURES, PARTICLES, QUERIES, BETA = 8, 500, 20, 10.0
rng = np.random.default_rng(0)
trajectories = rng.normal(size=(40, FEATURES))


def mean_direction(belief):
    mean = belief.mean()                      # sum_r b(r) r over the belief's own rewards
    return mean / np.linalg.norm(mean)


def candidates(belief):
    robot = trajectories[np.argmax(trajectories @ mean_direction(belief))]
    nearest = np.argsort(np.linalg.norm(trajectories - robot, axis=1))[1:6]
    return [
        rrc.QueryBatch.comparisons(trajectories, beta=BETA),
        rrc.QueryBatch.demonstration(trajectories, beta=BETA),
        rrc.Feedback("correction", trajectories[nearest], beta=BETA),
        rrc.Feedback("off", np.stack([0.5 * robot, robot]), beta=BETA, labels=("off", "continue")),
    ]


def learn(belief, true_reward, seed):
    def select(current):                      # (query, gain): the loop records the gain
        return rrc.best_query(candidates(current), current, rrc.InformationGain())

    def angle(current):
        direction = mean_direction(current)
        return np.degrees(np.arccos(np.clip(direction @ true_reward, -1.0, 1.0)))

    human = rrc.BoltzmannHuman(true_reward, BETA, np.random.default_rng(seed))
    run = rrc.active_learning(belief, select, human, QUERIES,
                              measure=lambda current: {"angle": angle(current)})
    return [record["angle"] for record in run.records], [f.kind for f in run.feedback]


grid_angles, particle_angles, kinds = [], [], []
for seed in range(3):
    true_reward = rrc.sphere_samples(1, FEATURES, np.random.default_rng(100 + seed))[0]
    grid = rrc.sphere_samples(PARTICLES, FEATURES, np.random.default_rng(seed))
    grid_angles.append(learn(rrc.GridBelief.uniform(grid), true_reward, seed)[0])
    particles = rrc.ParticleBelief.uniform(PARTICLES, FEATURES, np.random.default_rng(seed))
    angles, asked = learn(particles, true_reward, seed)
    particle_angles.append(angles)
    kinds += asked

print("queries  fixed grid  particles   (mean angle to the true reward, degrees)")
for count in (0, 5, 10, 15, 20):
    print(f"{count:7d}  {np.mean(grid_angles, axis=0)[count]:10.1f}  "
          f"{np.mean(particle_angles, axis=0)[count]:9.1f}")
print("kinds asked:", {kind: kinds.count(kind) for kind in sorted(set(kinds))})
