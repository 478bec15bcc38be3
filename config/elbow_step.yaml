# Elbow arm joint step: q1 0 -> 50 deg, q2 -90 -> -60 deg at t = 0, 3 s, PD by default.
#   space-docking simulate elbow_step --out out/step
#   space-docking simulate elbow_step --controller sliding_mode_controller --out ...
# The thesis gives the step's target only; the start (0, -90) deg is our choice.
scenario:
  ros__parameters:
    description: "Elbow arm joint step q1 -> 50 deg, q2 -> -60 deg, 3 s, 1 kHz; PD by default."
    namespace: elbow
    include: [elbow_2dof.yaml]
    nodes: [plant_simulator, ik_trajectory, pd_controller]
    expect: "Every controller settles on the target; the step itself is beyond any rate limit."

/**/plant_simulator:
  ros__parameters:
    dt: 0.001                        # control period [s] (1 kHz); integration: substeps / dt
    substeps: 1
    publish.aux_every: 10            # the hand's pose and twist, /clock at 100 Hz, for viewing
                                     # (every state is in joint_states: the analysis reads it)
    duration: 3.0
    # At rest at the step's start (the table's first sample, just before the jump) [rad].
    initial_positions: [0.0, -1.5707963267948966]
    initial_velocities: [0.0, 0.0]

/**/ik_trajectory:
  ros__parameters:
    trajectory:
      type: step
      step:
        start: [0.0, -90.0]          # [deg]
        target: [50.0, -60.0]        # [deg], thesis
        time: 0.0                    # [s]
        smooth: false                # a true step, as the thesis
    planning:
      duration: 3.0                  # [s]
      dt: 0.001                      # [s]
      # A jump has an unbounded rate, beyond every limit and no time scale fixes it; the
      # thesis applied the step as is, so the rate limits are ignored. For a move within
      # Table 10 use smooth: true with rise_time >= 1.07 s and rate_policy reject.
      rate_policy: ignore

/**/pd_controller:
  ros__parameters:
    internals_every: 10              # ~/internals at 100 Hz (carried to a --controller swapped in)
