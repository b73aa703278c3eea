# dynamic_reconfigure description of dwa_local_planner's DWAPlanner.cfg, as its generator (parameter_generator_catkin)
# produces it: groups, and parameters in declaration order with their bounds filled in.
# Written by scripts/gen_reconfigure_specs.py from cfg/source/DWAPlanner.cfg; served by src/ros/reconfigure.rs.
name: DWAPlanner
groups:
  - {name: "Default", type: "", parent: 0, id: 0, state: true}
parameters:
  - name: max_vel_trans
    type: double
    level: 0
    description: "The absolute value of the maximum translational velocity for the robot in m/s"
    default: 0.55
    min: 0.0
    max: .inf
    group: 0
  - name: min_vel_trans
    type: double
    level: 0
    description: "The absolute value of the minimum translational velocity for the robot in m/s"
    default: 0.1
    min: 0.0
    max: .inf
    group: 0
  - name: max_vel_x
    type: double
    level: 0
    description: "The maximum x velocity for the robot in m/s"
    default: 0.55
    min: -.inf
    max: .inf
    group: 0
  - name: min_vel_x
    type: double
    level: 0
    description: "The minimum x velocity for the robot in m/s"
    default: 0.0
    min: -.inf
    max: .inf
    group: 0
  - name: max_vel_y
    type: double
    level: 0
    description: "The maximum y velocity for the robot in m/s"
    default: 0.1
    min: -.inf
    max: .inf
    group: 0
  - name: min_vel_y
    type: double
    level: 0
    description: "The minimum y velocity for the robot in m/s"
    default: -0.1
    min: -.inf
    max: .inf
    group: 0
  - name: max_vel_theta
    type: double
    level: 0
    description: "The absolute value of the maximum rotational velocity for the robot in rad/s"
    default: 1.0
    min: 0.0
    max: .inf
    group: 0
  - name: min_vel_theta
    type: double
    level: 0
    description: "The absolute value of the minimum rotational velocity for the robot in rad/s"
    default: 0.4
    min: 0.0
    max: .inf
    group: 0
  - name: acc_lim_x
    type: double
    level: 0
    description: "The acceleration limit of the robot in the x direction"
    default: 2.5
    min: 0.0
    max: 20.0
    group: 0
  - name: acc_lim_y
    type: double
    level: 0
    description: "The acceleration limit of the robot in the y direction"
    default: 2.5
    min: 0.0
    max: 20.0
    group: 0
  - name: acc_lim_theta
    type: double
    level: 0
    description: "The acceleration limit of the robot in the theta direction"
    default: 3.2
    min: 0.0
    max: 20.0
    group: 0
  - name: acc_lim_trans
    type: double
    level: 0
    description: "The absolute value of the maximum translational acceleration for the robot in m/s^2"
    default: 0.1
    min: 0.0
    max: .inf
    group: 0
  - name: prune_plan
    type: bool
    level: 0
    description: "Start following closest point of global plan, not first point (if different)."
    default: false
    min: false
    max: true
    group: 0
  - name: xy_goal_tolerance
    type: double
    level: 0
    description: "Within what maximum distance we consider the robot to be in goal"
    default: 0.1
    min: -.inf
    max: .inf
    group: 0
  - name: yaw_goal_tolerance
    type: double
    level: 0
    description: "Within what maximum angle difference we consider the robot to face goal direction"
    default: 0.1
    min: -.inf
    max: .inf
    group: 0
  - name: trans_stopped_vel
    type: double
    level: 0
    description: "Below what maximum velocity we consider the robot to be stopped in translation"
    default: 0.1
    min: -.inf
    max: .inf
    group: 0
  - name: theta_stopped_vel
    type: double
    level: 0
    description: "Below what maximum rotation velocity we consider the robot to be stopped in rotation"
    default: 0.1
    min: -.inf
    max: .inf
    group: 0
  - name: sim_time
    type: double
    level: 0
    description: "The amount of time to roll trajectories out for in seconds"
    default: 1.7
    min: 0.0
    max: .inf
    group: 0
  - name: sim_granularity
    type: double
    level: 0
    description: "The granularity with which to check for collisions along each trajectory in meters"
    default: 0.025
    min: 0.0
    max: .inf
    group: 0
  - name: angular_sim_granularity
    type: double
    level: 0
    description: "The granularity with which to check for collisions for rotations in radians"
    default: 0.1
    min: 0.0
    max: .inf
    group: 0
  - name: path_distance_bias
    type: double
    level: 0
    description: "The weight for the path distance part of the cost function"
    default: 32.0
    min: 0.0
    max: .inf
    group: 0
  - name: goal_distance_bias
    type: double
    level: 0
    description: "The weight for the goal distance part of the cost function"
    default: 24.0
    min: 0.0
    max: .inf
    group: 0
  - name: occdist_scale
    type: double
    level: 0
    description: "The weight for the obstacle distance part of the cost function"
    default: 0.01
    min: 0.0
    max: .inf
    group: 0
  - name: twirling_scale
    type: double
    level: 0
    description: "The weight for penalizing any changes in robot heading"
    default: 0.0
    min: 0.0
    max: .inf
    group: 0
  - name: stop_time_buffer
    type: double
    level: 0
    description: "The amount of time that the robot must stop before a collision in order for a trajectory to be considered valid in seconds"
    default: 0.2
    min: 0.0
    max: .inf
    group: 0
  - name: oscillation_reset_dist
    type: double
    level: 0
    description: "The distance the robot must travel before oscillation flags are reset, in meters"
    default: 0.05
    min: 0.0
    max: .inf
    group: 0
  - name: oscillation_reset_angle
    type: double
    level: 0
    description: "The angle the robot must turn before oscillation flags are reset, in radians"
    default: 0.2
    min: 0.0
    max: .inf
    group: 0
  - name: forward_point_distance
    type: double
    level: 0
    description: "The distance from the center point of the robot to place an additional scoring point, in meters"
    default: 0.325
    min: -.inf
    max: .inf
    group: 0
  - name: scaling_speed
    type: double
    level: 0
    description: "The absolute value of the velocity at which to start scaling the robot's footprint, in m/s"
    default: 0.25
    min: 0.0
    max: .inf
    group: 0
  - name: max_scaling_factor
    type: double
    level: 0
    description: "The maximum factor to scale the robot's footprint by"
    default: 0.2
    min: 0.0
    max: .inf
    group: 0
  - name: vx_samples
    type: int
    level: 0
    description: "The number of samples to use when exploring the x velocity space"
    default: 3
    min: 1
    max: 2147483647
    group: 0
  - name: vy_samples
    type: int
    level: 0
    description: "The number of samples to use when exploring the y velocity space"
    default: 10
    min: 1
    max: 2147483647
    group: 0
  - name: vth_samples
    type: int
    level: 0
    description: "The number of samples to use when exploring the theta velocity space"
    default: 20
    min: 1
    max: 2147483647
    group: 0
  - name: use_dwa
    type: bool
    level: 0
    description: "Use dynamic window approach to constrain sampling velocities to small window."
    default: true
    min: false
    max: true
    group: 0
  - name: restore_defaults
    type: bool
    level: 0
    description: "Restore to the original configuration."
    default: false
    min: false
    max: true
    group: 0
