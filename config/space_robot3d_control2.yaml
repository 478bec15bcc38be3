# 3-D reference docking case with APM control 2 (the speed schedule in the potential).
# Start: the spacecraft at rest at the origin, identity attitude; the Panda in its "ready"
# pose (0, -pi/4, 0, -3 pi/4, 0, pi/2, pi/4) rad, the tool centre point at
# (0.30689, 0, 0.48688) m pointing down. Port: start + (0.12, -0.10, -0.08) m (0.1755 m, an
# offset in all three axes) and the start attitude turned 25 deg about the skew axis
# (1, 2, -1)/sqrt(6) (world axes). Inside the workspace: a fixed-base inverse kinematics
# reaches it with every joint at least 1.1 rad inside its limits
# (test/test_space_robot3d.py checks it). The wall is the plane through the port,
# perpendicular to the straight path, its normal towards the robot.
# Gains respect the zero-order hold at dt = 0.01 s (DESIGN.md, 3-D docking): k3 = ktheta = 0.5
# N m s/rad for wrist task inertias of 0.007-0.1 kg m^2; null-space damping kn_null = 1 for
# the one self-motion of a 7-DOF arm on a 6-D task.
#   space-docking simulate space_robot3d_control2 --out out/c2_3d
scenario:
  ros__parameters:
    description: "3-D APM control 2: a Panda on a 2,540 kg spacecraft docks on a port offset in x, y and z with a 25 deg skew attitude error; the speed and attitude schedules bring the tool centre point onto the port with no precontact."
    namespace: space_robot3d
    include: [space_robot3d.yaml]
    nodes: [plant_simulator, apm_control2]

/**/plant_simulator:
  ros__parameters:
    # base_x, base_y, base_z [m], base_qx, base_qy, base_qz, base_qw, panda_joint1..7 [rad]
    initial_positions: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
                        0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0,
                        1.5707963267948966, 0.7853981633974483]
    dt: 0.01
    substeps: 1
    duration: 60.0
    effort_limits: [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]   # the URDF's [N m]
    wall:
      point: [0.4268905856748122, -0.10000000000000027, 0.4068822047705315]   # = the port [m]
      normal: [-0.6837634587578276, 0.5698028822981897, 0.45584230583855173]  # towards the robot

/**/apm_control2:
  ros__parameters:
    target:
      # port: position [m], quaternion (qx, qy, qz, qw)
      pose: [0.4268905856748122, -0.10000000000000027, 0.4068822047705315,
             -0.9762960143389195, 0.08836102261675066, 0.176722197538788, 0.0883611168168672]
    gains:              # Eq. 23: kp = k1, ktheta = k3
      kp: 20.0
      ktheta: 0.5
      k1: 20.0
      k3: 0.5
      kn_null: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    schedule:           # Table 3's shape scaled to the 0.1755 m path: 0.25, 0.75, 1.0 of it
      breakpoints: [0.043875, 0.131625, 0.1755]   # [m]
      v_max: 0.01                                  # [m/s]
      v_min: 0.0005                                # [m/s]
      angular_breakpoints: [0.1090830782496456, 0.32724923474893675, 0.4363323129985824]  # 6.25, 18.75, 25 deg
      omega_max: 0.04363323129985824               # 2.5 deg/s
      omega_min: 0.004363323129985824              # 0.25 deg/s (DESIGN.md: not as tiny as v_min)
