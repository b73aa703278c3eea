# dynamic_reconfigure description of base_local_planner's BaseLocalPlanner.cfg, as its generator (parameter_generator_catkin)
# produces it: groups, and parameters in declaration order with their bounds filled in.
# Written by scripts/gen_reconfigure_specs.py from cfg/source/BaseLocalPlanner.cfg; served by src/ros/reconfigure.rs.
name: BaseLocalPlanner
groups:
  - {name: "Default", type: "", parent: 0, id: 0, state: true}
parameters:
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
  - name: max_vel_x
    type: double
    level: 0
    description: "The maximum x velocity for the robot in m/s"
    default: 0.55
    min: 0.0
    max: 20.0
    group: 0
  - name: min_vel_x
    type: double
    level: 0
    description: "The minimum x velocity for the robot in m/s"
    default: 0.0
    min: 0.0
    max: 20.0
    group: 0
  - name: max_vel_theta
    type: double
    level: 0
    description: "The absolute value of the maximum rotational velocity for the robot in rad/s"
    default: 1.0
    min: 0.0
    max: 20.0
    group: 0
  - name: min_vel_theta
    type: double
    level: 0
    description: "The absolute value of the minimum rotational velocity for the robot in rad/s"
    default: -1.0
    min: -20.0
    max: 0.0
    group: 0
  - name: min_in_place_vel_theta
    type: double
    level: 0
    description: "The absolute value of the minimum in-place rotational velocity the controller will explore"
    default: 0.4
    min: 0.0
    max: 20.0
    group: 0
  - name: sim_time
    type: double
    level: 0
    description: "The amount of time to roll trajectories out for in seconds"
    default: 1.7
    min: 0.0
    max: 10.0
    group: 0
  - name: sim_granularity
    type: double
    level: 0
    description: "The granularity with which to check for collisions along each trajectory in meters"
    default: 0.025
    min: 0.0
    max: 5.0
    group: 0
  - name: angular_sim_granularity
    type: double
    level: 0
    description: "The distance between simulation points for angular velocity should be small enough that the robot doesn't hit things"
    default: 0.025
    min: 0.0
    max: 1.5707963267948966
    group: 0
  - name: path_distance_bias
    type: double
    level: 0
    description: "The weight for the path distance part of the cost function"
    default: 0.6
    min: 0.0
    max: 5.0
    group: 0
  - name: goal_distance_bias
    type: double
    level: 0
    description: "The weight for the goal distance part of the cost function"
    default: 0.8
    min: 0.0
    max: 5.0
    group: 0
  - name: occdist_scale
    type: double
    level: 0
    description: "The weight for the obstacle distance part of the cost function"
    default: 0.01
    min: 0.0
    max: 5.0
    group: 0
  - name: oscillation_reset_dist
    type: double
    level: 0
    description: "The distance the robot must travel before oscillation flags are reset, in meters"
    default: 0.05
    min: 0.0
    max: 5.0
    group: 0
  - name: escape_reset_dist
    type: double
    level: 0
    description: "The distance the robot must travel before oscillation flags are reset, in meters"
    default: 0.1
    min: 0.0
    max: 5.0
    group: 0
  - name: escape_reset_theta
    type: double
    level: 0
    description: "The distance the robot must travel before oscillation flags are reset, in meters"
    default: 1.5707963267948966
    min: 0.0
    max: 5.0
    group: 0
  - name: vx_samples
    type: int
    level: 0
    description: "The number of samples to use when exploring the x velocity space"
    default: 20
    min: 1
    max: 300
    group: 0
  - name: vtheta_samples
    type: int
    level: 0
    description: "The number of samples to use when exploring the theta velocity space"
    default: 20
    min: 1
    max: 300
    group: 0
  - name: heading_lookahead
    type: double
    level: 0
    description: "How far the robot should look ahead of itself when differentiating between different rotational velocities"
    default: 0.325
    min: 0.0
    max: 5.0
    group: 0
  - name: holonomic_robot
    type: bool
    level: 0
    description: "Set this to true if the robot being controlled can take y velocities and false otherwise"
    default: true
    min: false
    max: true
    group: 0
  - name: escape_vel
    type: double
    level: 0
    description: "The velocity to use while backing up"
    default: -0.1
    min: -2.0
    max: 2.0
    group: 0
  - name: dwa
    type: bool
    level: 0
    description: "Set this to true to use the Dynamic Window Approach, false to use acceleration limits"
    default: false
    min: false
    max: true
    group: 0
  - name: heading_scoring
    type: bool
    level: 0
    description: "Set this to true to use the Dynamic Window Approach, false to use acceleration limits"
    default: false
    min: false
    max: true
    group: 0
  - name: heading_scoring_timestep
    type: double
    level: 0
    description: "How far to look ahead in time when we score heading based trajectories"
    default: 0.1
    min: 0.0
    max: 1.0
    group: 0
  - name: simple_attractor
    type: bool
    level: 0
    description: "Set this to true to allow simple attraction to a goal point instead of intelligent cost propagation"
    default: false
    min: false
    max: true
    group: 0
  - name: y_vels
    type: str
    level: 0
    description: "A comma delimited list of the y velocities the controller will explore"
    default: "-0.3,-0.1,0.1,-0.3"
    min: ""
    max: ""
    group: 0
  - name: restore_defaults
    type: bool
    level: 0
    description: "Retore to the default configuration"
    default: false
    min: false
    max: true
    group: 0
