# Default parameters of planner_node (a standard --ros-args --params-file file).
# Units: metres, seconds, kilograms. See README "ROS interface" for each parameter.
/**:
  ros__parameters:
    world_frame: world
    com_height: 0.8
    gravity: 9.81
    step_duration: 0.5
    double_support_ratio: 0.2
    zmp_basis: cubic
    nominal_step_length: 0.2
    max_step_length: 0.4
    nominal_step_width: 0.2
    min_step_width: 0.1
    max_step_width: 0.4
    min_step_duration: 0.3
    horizon_steps: 6
    sample_period: 0.04
    replan_on_state: true
    state_timeout: 0.5
    swing_compensation: false
    total_mass: 60.0
    swing_leg_mass: 6.0
    swing_height: 0.05
    control_delay: 0.0
    zmp_lag: 0.0
    # A robot whose measured state is noisy or whose CoM height is not known to a few per
    # cent: state_filter_time 0.03, omega_estimation_time 1.0 (README, "On a robot that is
    # not the planner's model"; without them, under noise, the footholds follow the noise).
    state_filter_time: 0.0
    omega_estimation_time: 0.0
    foothold_freeze_time: 0.0
    swing_foot_acceleration: 0.0
