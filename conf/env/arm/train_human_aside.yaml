# Training environment: the human stands off to the side (body axis, 1.3 m to the robot's
# right), the table low. Positions in metres in the robot's base frame (x forward, z up),
# configurations in radians (Franka Panda joint order). Placement chosen by
# `python -m pipelines.fig2.scene_search` (seed 0, its defaults; see conf/fig2.yaml).
_target_: rrc.envs.arm.features.ArmEnvironment
name: train_human_aside
table_height: -0.18
human_position: [0.89, -1.28, 0.0]
human_axis: [0.0, 0.0, 1.0]      # body: the human is a vertical line
start: [-1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8]
goal: [1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8]
