# Test environment: the human's arm reaches across just above the direct motion.
role: test
table_height: -0.09
human_position: [0.51, 0.0, 0.32]
human_axis: [0.0, 1.0, 0.0]
start: [-1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8]
goal: [1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8]
