# dynamic_reconfigure description of amcl's AMCL.cfg, as its generator (parameter_generator_catkin)
# produces it: groups, and parameters in declaration order with their bounds filled in.
# Written by scripts/gen_reconfigure_specs.py from cfg/source/AMCL.cfg; served by src/ros/reconfigure.rs.
name: AMCL
groups:
  - {name: "Default", type: "", parent: 0, id: 0, state: true}
parameters:
  - name: min_particles
    type: int
    level: 0
    description: "Minimum allowed number of particles."
    default: 100
    min: 0
    max: 1000
    group: 0
  - name: max_particles
    type: int
    level: 0
    description: "Mamimum allowed number of particles."
    default: 5000
    min: 0
    max: 10000
    group: 0
  - name: kld_err
    type: double
    level: 0
    description: "Maximum error between the true distribution and the estimated distribution."
    default: 0.01
    min: 0.0
    max: 1.0
    group: 0
  - name: kld_z
    type: double
    level: 0
    description: "Upper standard normal quantile for (1 - p), where p is the probability that the error on the estimated distribution will be less than kld_err."
    default: 0.99
    min: 0.0
    max: 1.0
    group: 0
  - name: update_min_d
    type: double
    level: 0
    description: "Translational movement required before performing a filter update."
    default: 0.2
    min: 0.0
    max: 5.0
    group: 0
  - name: update_min_a
    type: double
    level: 0
    description: "Rotational movement required before performing a filter update."
    default: 0.5235987755982988
    min: 0.0
    max: 6.283185307179586
    group: 0
  - name: resample_interval
    type: int
    level: 0
    description: "Number of filter updates required before resampling."
    default: 2
    min: 0
    max: 20
    group: 0
  - name: transform_tolerance
    type: double
    level: 0
    description: "Time with which to post-date the transform that is published, to indicate that this transform is valid into the future."
    default: 0.1
    min: 0.0
    max: 2.0
    group: 0
  - name: recovery_alpha_slow
    type: double
    level: 0
    description: "Exponential decay rate for the slow average weight filter, used in deciding when to recover by adding random poses. A good value might be 0.001."
    default: 0.0
    min: 0.0
    max: 0.5
    group: 0
  - name: recovery_alpha_fast
    type: double
    level: 0
    description: "Exponential decay rate for the fast average weight filter, used in deciding when to recover by adding random poses. A good value might be 0.1."
    default: 0.0
    min: 0.0
    max: 1.0
    group: 0
  - name: do_beamskip
    type: bool
    level: 0
    description: "When true skips laser scans when a scan doesnt work for a majority of particles"
    default: false
    min: false
    max: true
    group: 0
  - name: beam_skip_distance
    type: double
    level: 0
    description: "Distance from a valid map point before scan is considered invalid"
    default: 0.5
    min: 0.0
    max: 2.0
    group: 0
  - name: beam_skip_threshold
    type: double
    level: 0
    description: "Ratio of samples for which the scans are valid to consider as valid scan"
    default: 0.3
    min: 0.0
    max: 1.0
    group: 0
  - name: tf_broadcast
    type: bool
    level: 0
    description: "When true (the default), publish results via TF.  When false, do not."
    default: true
    min: false
    max: true
    group: 0
  - name: force_update_after_initialpose
    type: bool
    level: 0
    description: "When true, force a pose update after a new /initialpose is received."
    default: false
    min: false
    max: true
    group: 0
  - name: force_update_after_set_map
    type: bool
    level: 0
    description: "When true, force a pose update after a new map (and pose) has been set via the /set_map service."
    default: false
    min: false
    max: true
    group: 0
  - name: gui_publish_rate
    type: double
    level: 0
    description: "Maximum rate (Hz) at which scans and paths are published for visualization, -1.0 to disable."
    default: -1.0
    min: -1.0
    max: 100.0
    group: 0
  - name: save_pose_rate
    type: double
    level: 0
    description: "Maximum rate (Hz) at which to store the last estimated pose and covariance to the parameter server, in the variables ~initial_pose_* and ~initial_cov_*. This saved pose will be used on subsequent runs to initialize the filter. -1.0 to disable."
    default: 0.5
    min: -1.0
    max: 10.0
    group: 0
  - name: use_map_topic
    type: bool
    level: 0
    description: "When set to true, AMCL will subscribe to the map topic rather than making a service call to receive its map."
    default: false
    min: false
    max: true
    group: 0
  - name: first_map_only
    type: bool
    level: 0
    description: "When set to true, AMCL will only use the first map it subscribes to, rather than updating each time a new one is received."
    default: false
    min: false
    max: true
    group: 0
  - name: laser_min_range
    type: double
    level: 0
    description: "Minimum scan range to be considered; -1.0 will cause the laser's reported minimum range to be used."
    default: -1.0
    min: -1.0
    max: 1000.0
    group: 0
  - name: laser_max_range
    type: double
    level: 0
    description: "Maximum scan range to be considered; -1.0 will cause the laser's reported maximum range to be used."
    default: -1.0
    min: -1.0
    max: 1000.0
    group: 0
  - name: laser_max_beams
    type: int
    level: 0
    description: "How many evenly-spaced beams in each scan to be used when updating the filter."
    default: 30
    min: 0
    max: 250
    group: 0
  - name: laser_z_hit
    type: double
    level: 0
    description: "Mixture weight for the z_hit part of the model."
    default: 0.95
    min: 0.0
    max: 1.0
    group: 0
  - name: laser_z_short
    type: double
    level: 0
    description: "Mixture weight for the z_short part of the model."
    default: 0.1
    min: 0.0
    max: 1.0
    group: 0
  - name: laser_z_max
    type: double
    level: 0
    description: "Mixture weight for the z_max part of the model."
    default: 0.05
    min: 0.0
    max: 1.0
    group: 0
  - name: laser_z_rand
    type: double
    level: 0
    description: "Mixture weight for the z_rand part of the model."
    default: 0.05
    min: 0.0
    max: 1.0
    group: 0
  - name: laser_sigma_hit
    type: double
    level: 0
    description: "Standard deviation for Gaussian model used in z_hit part of the model."
    default: 0.2
    min: 0.0
    max: 10.0
    group: 0
  - name: laser_lambda_short
    type: double
    level: 0
    description: "Exponential decay parameter for z_short part of model."
    default: 0.1
    min: 0.0
    max: 10.0
    group: 0
  - name: laser_likelihood_max_dist
    type: double
    level: 0
    description: "Maximum distance to do obstacle inflation on map, for use in likelihood_field model."
    default: 2.0
    min: 0.0
    max: 20.0
    group: 0
  - name: laser_model_type
    type: str
    level: 0
    description: "Which model to use, either beam, likelihood_field or likelihood_field_prob."
    default: "likelihood_field"
    min: ""
    max: ""
    group: 0
    edit_method: "{'enum': [{'name': 'beam_const', 'type': 'str', 'value': 'beam', 'srcline': 54, 'srcfile': 'AMCL.cfg', 'description': 'Use beam laser model', 'ctype': 'std::string', 'cconsttype': 'const char * const'}, {'name': 'likelihood_field_const', 'type': 'str', 'value': 'likelihood_field', 'srcline': 54, 'srcfile': 'AMCL.cfg', 'description': 'Use likelihood_field laser model', 'ctype': 'std::string', 'cconsttype': 'const char * const'}, {'name': 'likelihood_field_prob', 'type': 'str', 'value': 'likelihood_field_prob', 'srcline': 54, 'srcfile': 'AMCL.cfg', 'description': 'Use likelihood_field_prob laser model', 'ctype': 'std::string', 'cconsttype': 'const char * const'}], 'enum_description': 'Laser Models'}"
  - name: odom_model_type
    type: str
    level: 0
    description: "Which model to use, diff, omni, diff-corrected, or omni-corrected"
    default: "diff"
    min: ""
    max: ""
    group: 0
    edit_method: "{'enum': [{'name': 'diff_const', 'type': 'str', 'value': 'diff', 'srcline': 58, 'srcfile': 'AMCL.cfg', 'description': 'Use diff odom model', 'ctype': 'std::string', 'cconsttype': 'const char * const'}, {'name': 'omni_const', 'type': 'str', 'value': 'omni', 'srcline': 59, 'srcfile': 'AMCL.cfg', 'description': 'Use omni odom model', 'ctype': 'std::string', 'cconsttype': 'const char * const'}, {'name': 'diff_corrected_const', 'type': 'str', 'value': 'diff-corrected', 'srcline': 60, 'srcfile': 'AMCL.cfg', 'description': 'Use corrected diff odom model', 'ctype': 'std::string', 'cconsttype': 'const char * const'}, {'name': 'omni_corrected_const', 'type': 'str', 'value': 'omni-corrected', 'srcline': 61, 'srcfile': 'AMCL.cfg', 'description': 'Use corrected omni odom model', 'ctype': 'std::string', 'cconsttype': 'const char * const'}], 'enum_description': 'Odom Models'}"
  - name: odom_alpha1
    type: double
    level: 0
    description: "Specifies the expected noise in odometry's rotation estimate from the rotational component of the robot's motion."
    default: 0.2
    min: 0.0
    max: 10.0
    group: 0
  - name: odom_alpha2
    type: double
    level: 0
    description: "Specifies the expected noise in odometry's rotation estimate from the translational component of the robot's motion."
    default: 0.2
    min: 0.0
    max: 10.0
    group: 0
  - name: odom_alpha3
    type: double
    level: 0
    description: "Specifies the expected noise in odometry's translation estimate from the translational component of the robot's motion."
    default: 0.2
    min: 0.0
    max: 10.0
    group: 0
  - name: odom_alpha4
    type: double
    level: 0
    description: "Specifies the expected noise in odometry's translation  estimate from the rotational component of the robot's motion."
    default: 0.2
    min: 0.0
    max: 10.0
    group: 0
  - name: odom_alpha5
    type: double
    level: 0
    description: "Translation-related noise parameter (only used if model is omni)."
    default: 0.2
    min: 0.0
    max: 10.0
    group: 0
  - name: odom_frame_id
    type: str
    level: 0
    description: "Which frame to use for odometry."
    default: "odom"
    min: ""
    max: ""
    group: 0
  - name: base_frame_id
    type: str
    level: 0
    description: "Which frame to use for the robot base."
    default: "base_link"
    min: ""
    max: ""
    group: 0
  - name: global_frame_id
    type: str
    level: 0
    description: "The name of the coordinate frame published by the localization system."
    default: "map"
    min: ""
    max: ""
    group: 0
  - name: restore_defaults
    type: bool
    level: 0
    description: "Retsore the default configuration"
    default: false
    min: false
    max: true
    group: 0
