# Beyond the paper: INQUIRE's linear_combo protocol, rrc's learner and methods (D-32).
#   python -m pipelines.linear_domain [key=value ...]
defaults:
  - base
  - _self_
  - experiment: null        # experiment=linear_domain_smoke shrinks it for CI

domain: linear_combo        # or linear_dynamical_system, INQUIRE's second domain (pipelines/linear_domain/lds.py)
true_rewards: 10            # INQUIRE's --tasks: successive draws of default_rng(42); the first is its reward
runs: 10                    # runs on INQUIRE's reward (--runs 10)
runs_per_other_reward: 2    # runs on each of the other true rewards (the mean over true rewards)
queries: 20                 # --queries 20
samples: 1000               # -N 1000: fresh trajectories per query, and the teacher's pools
weight_samples: 100         # -M 100: the particles
beta: 20.0                  # every kind in the learner's model
binary: threshold           # threshold: the teacher's rule (D-25); set_valued: INQUIRE's reading (D-27)
candidates:                 # built fresh from each query's sample (D-32)
  pairs: 200                # preferences: every pair of the first 200 trajectories
  binary: 25                # binary labels of the first 25 trajectories
methods:                    # each kind alone, all kinds by two scorers, a random kind
  - preferences
  - binary
  - corrections
  - all_kinds
  - all_kinds_regret
  - random_kind
teacher_max_batches: 100000 # the correction pool's bound, in batches of `samples` (docs/linear_domain.md)
teachers: null              # issue 30 (D-37): a list of optimal, boltzmann, local_edit adds a `teacher` column
readings: null              # a list of sample (rrc's), pairwise (INQUIRE's) adds a `reading` column
candidate_sets: null        # a list of subset (the candidates above), full (INQUIRE's) adds a `candidates` column
teacher_neighbours: 20      # local_edit: the neighbourhood, the pool's trajectories nearest to the shown one
inquire_max_iterations:     # INQUIRE's learner: the bound on its gradient ascent's iterations per update (D-39)
  pairwise: 100000          # its own reading: its code's bound (the reproduction of its numbers)
  sample: 100000
