# Test environment: the human stands in front of the robot, in the way of the direct motion.
role: test
table_height: -0.01
human_position: [0.65, -0.19, 0.0]
human_axis: [0.0, 0.0, 1.0]
start: [-1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8]
goal: [1.0, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8]
