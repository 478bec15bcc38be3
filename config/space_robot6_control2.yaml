# Soft docking of the redundant space robot (five arms and a hand) with APM
# control 2 and null-space damping (issue #5). Gains and schedule as the 3-link
# reference (Table 2 manipulator, Table 3); same start, target and wall as
# space_robot6_control2_paper.yaml (the law unchanged, the measured baseline).
# Cause: with n = 6 joints for a 3-DOF task, J^T K J damps only the hand; the 3-D
# self-motion (J qdot = 0) keeps the speed it picked up while the arm accelerated,
# so after docking the joints drift at up to 0.05 deg/s (4.7 deg by 200 s) while the
# hand holds. Plain joint damping -Kn qdot (gains.kn) also brakes the hand:
# Kn = 5-20 N m s/rad gave -0.2 mm of precontact.
# Remedy: gains.kn_null = 100 N m s/rad per joint, Q += -N^T Kn_null N qdot with the
# dynamically consistent projector N = I - M*^-1 J^T (J M*^-1 J^T)^-1 J (M*: the
# free-floating joint-space inertia, Eq. 7; J: the GJM). J M*^-1 N^T = 0, so it gives
# the hand no acceleration, and it adds -(N qdot)^T Kn_null (N qdot) <= 0 to dW/dt.
# The self-motion inertia at the start is 112-588 kg m^2: time constants 1-6 s.
# Result (in process, 120 s): the hand as in the baseline (no precontact, lowest
# point +0.049 mm, docked at 99.62 s against 99.61 s, schedule error 0.027, path
# deviation 3.0 mm); the self-motion speed |N qdot| at docking 4e-5 deg/s (baseline
# 0.045), 2e-6 deg/s at 120 s; the joints move 0.04 deg from docking to 120 s
# (baseline 0.96 deg), all of it the hand's last millimetre of approach (1 mm at
# docking, 0.05 mm at 120 s); W never rises.
#   space-docking simulate space_robot6_control2 --out out/r6c2
scenario:
  ros__parameters:
    description: "Redundant space robot (n = 6), control 2 through the 3 x 6 GJM with null-space damping: docks with no precontact, no joint drift afterwards."
    namespace: space_robot
    include: [space_robot6.yaml]
    nodes: [plant_simulator, apm_control2]

/**/plant_simulator:
  ros__parameters:
    # base_x, base_y, base_yaw, arm1..arm5, hand  [m, m, rad, rad x 6]
    initial_positions: [0.0, 0.0, 0.0, 0.7853981633974483, -1.5707963267948966,
                        1.5707963267948966, -1.5707963267948966, 1.5707963267948966,
                        -1.5707963267948966]
    dt: 0.01
    substeps: 1
    duration: 120.0
    wall:
      point: [13.813708498984761, 0.4142135623730949]   # = the target [m]
      normal: [-1.0, 1.0]                                # towards the robot

/**/apm_control2:
  ros__parameters:
    target:
      pose: [13.813708498984761, 0.4142135623730949, -0.7853981633974483]
    gains:              # Table 2, manipulator; Eq. 23: kp = k1, ktheta = k3
      kp: 180.0
      ktheta: 180.0
      k1: 180.0
      k3: 180.0
      # null-space damping per joint [N m s/rad]: damps J qdot = 0 motion only
      kn_null: [100.0, 100.0, 100.0, 100.0, 100.0, 100.0]
    schedule:           # Eq. 35, Table 3
      breakpoints: [0.3536, 1.0607, 1.4142]   # ep1, ep2, ep_ini [m]
      v_max: 0.05                              # [m/s]
      v_min: 0.0001                            # [m/s]
      omega_max: 0.0    # initial and final attitude parallel: omega_d = 0
      omega_min: 0.0
