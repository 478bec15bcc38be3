# Soft docking of the redundant space robot (five arms and a hand) with APM
# control 2 exactly as for the 3-link reference (Table 2 manipulator gains,
# Table 3 schedule), through the 3 x 6 GJM with no augmented Jacobian and no
# extra damping: the measured baseline for space_robot6_control2.yaml.
# Start like the 3-link reference, continued as a zigzag: base at the origin with
# zero attitude, joints (45, -90, 90, -90, 90, -90) deg, so the arms point
# alternately at +45 and -45 deg and the hand at -45 deg; the hand endpoint starts
# at (12.8137, 1.4142) m. Target: start + (1, -1) m (sqrt(2) m along the hand axis)
# at the initial attitude; the wall passes through it, perpendicular to the path.
# Result (in process): no precontact (+0.049 mm at 120 s, +0.0007 mm by 200 s),
# docked at 99.6 s, schedule error 0.027, path deviation 3.0 mm. J^T K J leaves
# the 3-D null space undamped: after docking the joints keep drifting at up to
# 0.05 deg/s (arm 5; 0.96 deg from docking to 120 s, 4.7 deg by 200 s) while the
# hand holds. space_robot6_control2.yaml adds null-space damping.
#   space-docking simulate space_robot6_control2_paper --out out/r6c2p
scenario:
  ros__parameters:
    description: "Redundant space robot (n = 6), control 2 unchanged through the 3 x 6 GJM: docks with no precontact, the joints drift in the null space afterwards."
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
    schedule:           # Eq. 35, Table 3
      breakpoints: [0.3536, 1.0607, 1.4142]   # ep1, ep2, ep_ini [m]
      v_max: 0.05                              # [m/s]
      v_min: 0.0001                            # [m/s]
      omega_max: 0.0    # initial and final attitude parallel: omega_d = 0
      omega_min: 0.0
