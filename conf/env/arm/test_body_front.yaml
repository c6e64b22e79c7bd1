# Test environment: the human stands in front of the robot, in the way of the direct motion.
# Placement chosen by `python -m pipelines.fig2.scene_search` (seed 0).
_target_: rrc.envs.arm.features.ArmEnvironment
name: test_body_front
table_height: -0.1
human_position: [0.75, 0.02, 0.0]
human_axis: [0.0, 0.0, 1.0]
start: [-1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8]
goal: [1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8]
