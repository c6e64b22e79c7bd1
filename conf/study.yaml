# A user study in a browser (docs/study.md): a person (or a simulated human) answers queries of
# every feedback kind the world grounds, the learner picks each query, the session is a dataset.
#   python -m pipelines.study [key=value ...]     python -m pipelines.study env=lava_paper
#   python -m pipelines.replay <session folder>   python -m pipelines.study_aggregate <study folder>
defaults:
  - base
  - env: rgb_worlds
  - selection: information_gain
  - belief: grid              # grid (the reward space's points) or particles
  - human: null               # null: a person answers; rational or boltzmann: a simulated human
  - _self_
  - study_env: ${env}         # what goes with the env: its reward space, sizes and kinds
  - experiment: null          # experiment=study_smoke: small sizes for tests and demos

port: 8020                  # 0: a free port the system picks
host: 127.0.0.1             # the address listened on (behind a TLS proxy: keep 127.0.0.1)
allowed_hosts: []           # Host header names accepted besides host (a proxy's public name)
participant: p1             # the session the printed address opens (others: /session/<id>)
# one folder per study; a folder that holds sessions resumes them (start with study_dir=<it>)
study_dir: ${paths.outputs}/studies/${now:%Y-%m-%d_%H-%M-%S}

# the kinds offered ("off" quoted: YAML reads a bare off as false); env=lava_paper offers its four
kinds: [comparison, demonstration, correction, "off", language, reward_punishment,
        credit_assignment, proxy_reward, ranking, rating, binary, weak_comparison, scale,
        set_valued]
# balanced: each participant's own order of the kinds in a fixed mix (design); best: the best
# query of any kind; round_robin: each kind in turn, one order for everyone
schedule: balanced
design:
  order: latin_square       # latin_square (a row per participant, as they start) or random
  mix: {}                   # kind: its number of queries; {}: an even split over the kinds
  repeat: false             # false: never the same query twice in a session
  attention_checks: 1       # queries whose answer the page itself says, flagged in the data
pages:                      # what a participant reads around the queries
  task: >-
    A robot moves on a grid of coloured cells, from the start (S) to the goal (G), one cell at a
    time. Think of what you would like it to do: which colours should it go through, and which
    should it avoid? Each question asks you about paths on the grid. Answer with your own
    preferences; there are no right or wrong answers. Each cell shows a letter for its colour,
    so you can tell the colours apart by the letters too.
  consent: >-
    This study records your answers, how long each took, and your answers to a short
    questionnaire, under a code that does not name you. They are used for research only. Taking
    part is voluntary, and you may stop at any time by closing the page.
  practice: true            # a practice question first (recorded as practice, not learned from)
  questionnaire:
    - {id: clarity, text: "How clear were the questions?",
       options: [Very unclear, Unclear, Neither clear nor unclear, Clear, Very clear]}
    - {id: comments, text: "Anything else you would like to tell us? (optional)"}
  debrief: >-
    Thank you for taking part. The robot used your answers to learn which colours you want it to
    go through. Your answers are saved.
  show_internals: false     # true: the robot's plan, belief and learning curve, and world names
costs: {}                   # kind: cost in nats, subtracted from its gain, e.g. +costs.demonstration=0.2
cost_mode: subtract         # subtract (score - cost) or per_cost (score / cost)
n_queries: 20               # queries per session
beta: 5.0                   # the rationality the answers are read with (and the simulated human's)
max_candidates: 8           # comparisons: pairs among this many paths per query set
min_weight: 1.0e-9          # rewards lighter than this leave the gain's sums (0 is exact)
true_reward: null           # index of r* in the reward space (regret); null: drawn per participant
                            # when a simulated human answers, unknown for a person

query_sets_per_world: 1     # env=rgb_worlds: the first start-goal pairs of each training world
scenes: []                  # env=lava_paper: the scenes asked about ([]: every scene)
trajectories:               # env=rgb_worlds: each query set's library (D-7, D-9)
  detour: 4
  noise_scale: 0.5
  noisy_per_reward: 1
grounding:                  # env=rgb_worlds (D-21)
  n_corrections: 6          # a correction's choice set: the robot's path and its nearest paths
  segment_length: 3         # credit assignment: moves per stretch of the robot's path
  proxy_count: 6            # proxy reward: proxies drawn from the reward space (seeded)
