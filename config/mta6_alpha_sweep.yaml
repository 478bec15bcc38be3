# The six-joint wind-tunnel arm (config/mta6.yaml) sweeping the model's angle of attack alpha from
# -10 deg to +20 deg and back (about the world's x (nose up)) in 4 s with its centre held, at 1 kHz, the
# payload varying as Table 9 says; PD by default (--controller swaps it).
#   space-docking simulate mta6_alpha_sweep --out out/mta6_alpha
#   space-docking simulate mta6_alpha_sweep --controller feedback_linearization_controller --out ...
# The controllers' own model is the nominal payload (its constant part) unless a controller
# is given model_mismatch: matched. docs/six-joint-arm.md has the four controllers' numbers.
scenario:
  ros__parameters:
    description: "Six-joint arm: the model's alpha -10 -> +20 -> -10 deg in 4 s, centre held, 1 kHz; PD by default."
    namespace: mta6
    include: [mta6.yaml]
    nodes: [plant_simulator, ik_trajectory, pd_controller]
    expect: "PD lags by degrees; PD+FF, FL and SMC hold the attitude within hundredths of a degree and the centre within a millimetre or less."

/**/plant_simulator:
  ros__parameters:
    dt: 0.001                        # control period [s] (1 kHz)
    substeps: 1
    publish.aux_every: 10            # the hand's pose and twist, /clock at 100 Hz, for viewing
                                     # (every state is in joint_states: the analysis reads it)
    duration: 4.0
    # At rest on the path at t = 0 (the IK of its first pose, from the home configuration) [rad]
    initial_positions: [0.0, 0.40924685625980434, 0.0, 0.5660506673217093, -1.1498304487809465, 0.0]
    initial_velocities: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]

/**/ik_trajectory:
  ros__parameters:
    trajectory:
      type: attitude_sweep
      attitude_sweep:
        angle: alpha
        range: [-10.0, 20.0]         # [deg] start, far end
        period: 4.0                  # [s] there and back
        other: 0.0                   # [deg] the other angle, held
        home: [0.0, 10.0, 0.0, 50.0, -60.0, 0.0]   # [deg] the pose at alpha = beta = 0
        center_offset: [0.0, 0.0, 0.0]             # [m]
    planning:
      duration: 4.0                  # [s]
      dt: 0.001                      # [s] look-up table period
      rate_policy: reject            # within Table 10's rates (peaks in the docs page)
      singular_tolerance: 0.001      # smallest singular value of the 6 x 6 Jacobian

/**/pd_controller:
  ros__parameters:
    internals_every: 10              # ~/internals at 100 Hz (carried to a --controller swapped in)
