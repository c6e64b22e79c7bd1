# Training environment: the human's arm reaches across above the workspace (arm axis along y),
# the table a little below the base.
role: training
table_height: -0.184
human_position: [0.483, 0.0, 0.564]
human_axis: [0.0, 1.0, 0.0]      # arm: the human is a horizontal line along y
start: [-1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8]
goal: [1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8]
