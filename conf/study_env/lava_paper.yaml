# @package _global_
# What goes with env=lava_paper in a study (conf/study.yaml picks this file by the env option):
# the lava world's two features (goal, lava) take a 2-D reward space (D-10), and its scenes
# ground comparisons, demonstrations, corrections and off (Figure 5).
defaults:
  - /reward_space: circle

kinds: [comparison, demonstration, correction, "off"]
