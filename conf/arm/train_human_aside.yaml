# Training environment: the human stands off to the side (body axis, 1.1 m to the robot's
# right), the table just below the sweep of the end effector. Positions in metres in the robot's
# base frame (x forward, z up), configurations in radians (Franka Panda joint order).
role: training
table_height: 0.06
human_position: [0.61, -1.14, 0.0]
human_axis: [0.0, 0.0, 1.0]      # body: the human is a vertical line
start: [-1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8]
goal: [1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8]
