# dwa_local_planner parameters for a holonomic (omni-wheel) base.
DWAPlannerROS:
  max_vel_x: 0.4
  min_vel_x: -0.1
  max_vel_y: 0.3
  min_vel_y: -0.3
  max_vel_trans: 0.4
  min_vel_trans: 0.05
  max_vel_theta: 1.0
  min_vel_theta: 0.2
  acc_lim_x: 1.0
  acc_lim_y: 1.0
  acc_lim_theta: 2.0
  xy_goal_tolerance: 0.15
  yaw_goal_tolerance: 0.2
  vx_samples: 6
  vy_samples: 7
  vth_samples: 10
  sim_time: 1.5
