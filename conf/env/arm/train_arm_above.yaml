# Training environment: the human's arm reaches across close in front of the robot, well above
# the motion (arm axis along y); the table just below the sweep of the end effector. Placement
# chosen by `python -m pipelines.fig2.scene_search` (seed 0).
_target_: rrc.envs.arm.features.ArmEnvironment
name: train_arm_above
table_height: 0.1
human_position: [0.41, 0.0, 0.89]
human_axis: [0.0, 1.0, 0.0]      # arm: the human is a horizontal line along y
start: [-1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8]
goal: [1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8]
