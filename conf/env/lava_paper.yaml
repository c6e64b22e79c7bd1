# The lava gridworld of Figure 5 (rrc/envs/gridworld/lava.py documents the features and the
# story).
# Maps: '.' free, 'L' lava, 'S' start, 'G' goal; cells are (row, col) from the top left.
# Paths are waypoints joined by straight row or column segments. These are Figure 5's scenes
# (pipelines/lava_scenes.py: figure5_scenes and held_out_layouts); edit a copy to try other layouts.
# instantiate gives (scenes, held-out layouts).
_target_: rrc.envs.gridworld.lava.make_lava
horizon: 12                  # every trajectory lasts this many steps (shorter ones are held)
goal_scale: 1.0              # factor on the goal-progress feature (1: progress 1 on the goal)

scenes:
  # The lava block has spurs to the edges: every correction crosses lava, off is rational.
  every_correction_crosses_lava:
    map: ["...L...", "..LLL..", "S.LLL.G", "..LLL..", "...L..."]
    robot: [[2, 0], [2, 6]]          # straight through the block: 3 lava steps
    stop_step: 1                      # off holds the robot on the robot path's cell 1
    corrections:                      # D-12: a fixed set of deformations of the robot's path
      - [[2, 0], [2, 1], [0, 1], [0, 5], [2, 5], [2, 6]]   # over the top row
      - [[2, 0], [2, 1], [4, 1], [4, 5], [2, 5], [2, 6]]   # along the bottom row
      - [[2, 0], [2, 1], [1, 1], [1, 5], [2, 5], [2, 6]]   # a tight detour
  # No spurs: the top and bottom detours avoid lava, correcting is rational.
  a_correction_avoids_lava:
    map: [".......", "..LLL..", "S.LLL.G", "..LLL..", "......."]
    robot: [[2, 0], [2, 6]]
    stop_step: 1
    corrections:
      - [[2, 0], [2, 1], [0, 1], [0, 5], [2, 5], [2, 6]]
      - [[2, 0], [2, 1], [4, 1], [4, 5], [2, 5], [2, 6]]
      - [[2, 0], [2, 1], [1, 1], [1, 5], [2, 5], [2, 6]]

held_out:                    # regret is averaged over these layouts
  wall_of_one: ["...L...", "...L...", "S..L..G", "...L...", "...L..."]
  wall_of_two: ["..LL...", "..LL...", "S.LL..G", "..LL...", "..LL..."]
  gap_beyond_horizon: ["S..L..G", "...L...", "...L...", "...L...", "......."]
  avoidable_block: [".......", "S.LL...", "..LL...", "..LL..G", "......."]
