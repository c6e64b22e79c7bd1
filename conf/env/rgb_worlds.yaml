# The eight RGB gridworlds of Figure 3 (D-6: colours are generated from `seed`);
# instantiate gives (training worlds, held-out worlds).
_target_: rrc.envs.gridworld.world.make_gridworlds
height: 25
width: 25
n_train: 4                # used for queries
n_test: 4                 # held out: regret is measured here
n_pairs: 10               # start-goal pairs per world
min_pair_distance: 10     # Manhattan distance between a start and its goal, at least
colouring: regions        # regions (flat Voronoi regions) or smooth (blurred noise)
n_regions: 6              # regions: random region centres per world
smoothness: 2.0           # smooth: width (cells) of the Gaussian blur
seed: 0                   # the worlds depend on this seed only (not on the run's `seed`)
