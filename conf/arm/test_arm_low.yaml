# Test environment: the human's arm reaches across just above the direct motion, the table is
# low.
role: test
table_height: 0.056
human_position: [0.611, 0.0, 0.484]
human_axis: [0.0, 1.0, 0.0]
start: [-1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8]
goal: [1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8]
