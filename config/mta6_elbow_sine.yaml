# elbow_sine on the six-joint arm reduced to the elbow plane (config/mta6_elbow_vertical.yaml:
# the URDF arm through Pinocchio, four joints locked): the same run as elbow_sine, which
# test_mta6.py checks to 1e-9 for the four controllers.
#   space-docking simulate mta6_elbow_sine --out out/mta6_sine
# The controllers' own model is the nominal payload (its constant part) unless a controller
# is given model_mismatch: matched; the plant carries the time-varying payload of Table 9.
scenario:
  ros__parameters:
    description: "The six-joint arm locked to the elbow plane on elbow_sine's path (Eq. 89), 3 s, 1 kHz; PD by default."
    namespace: elbow
    include: [mta6_elbow_vertical.yaml]
    nodes: [plant_simulator, ik_trajectory, pd_controller]
    expect: "PD lags by tens of degrees and does not converge; PD+FF, FL and SMC track within a fraction of a degree."

/**/plant_simulator:
  ros__parameters:
    # Control rate 1 / dt = 1 kHz (the effort is held over dt); plant integration rate
    # substeps / dt (RK4). Both are parameters.
    dt: 0.001
    substeps: 1
    publish.aux_every: 10            # the hand's pose and twist, /clock at 100 Hz, for viewing
                                     # (every state is in joint_states: the analysis reads it)
    duration: 3.0
    # On the path at t = 0, at rest: IK (branch plus) of Eq. (89)'s first point
    # (y, z) = (1.346, -0.3) m, i.e. (21.8118, -105.4926) deg. The path starts with a
    # non-zero velocity, so the run starts off the reference in velocity.
    initial_positions: [0.38068758710041173, -1.8411939912972761]
    initial_velocities: [0.0, 0.0]

/**/ik_trajectory:
  ros__parameters:
    trajectory:
      type: sinusoid
      sinusoid:                      # Eq. (89): x_i = center_i + amplitude_i sin(2 pi f t)
        center: [1.346, -0.3]        # (y, z) [m]
        amplitude: [0.5, 0.8]        # [m]
        frequency: 1.0               # [Hz]
        phase: [0.0, 0.0]            # [rad]
    planning:
      duration: 3.0                  # [s], the run's duration
      dt: 0.001                      # [s], look-up table period
      # At 1 Hz the path needs 236 deg/s and 1630 deg/s^2 at the elbow, 3239 deg/s^2 at
      # the wrist: beyond Table 10's rate limits (197 deg/s, 253.5 and 479.4 deg/s^2; the
      # largest frequency that fits is 0.385 Hz). The thesis checked positions only, so
      # to reproduce it the rate limits are ignored here (the metrics still report the
      # peaks, the required time scale and the limit violations of the run).
      rate_policy: ignore
      branch: auto                   # the IK branch inside Table 10's position limits

/**/pd_controller:
  ros__parameters:
    internals_every: 10              # ~/internals at 100 Hz (carried to a --controller swapped in)
