# Test environment: the human's arm reaches across just above the direct motion.
# Placement chosen by `python -m pipelines.fig2.scene_search` (seed 0).
_target_: rrc.envs.arm.features.ArmEnvironment
name: test_arm_low
table_height: 0.03
human_position: [0.51, 0.0, 0.44]
human_axis: [0.0, 1.0, 0.0]
start: [-1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8]
goal: [1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8]
