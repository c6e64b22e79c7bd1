# Training environment: the human's arm reaches across far in front of the robot at shoulder
# height (arm axis along y); the table is low.
role: training
table_height: -0.27
human_position: [1.48, 0.0, 0.76]
human_axis: [0.0, 1.0, 0.0]      # arm: the human is a horizontal line along y
start: [-1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8]
goal: [1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8]
