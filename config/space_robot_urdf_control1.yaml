# space_robot_control1.yaml with the robot from its URDF on a free-flyer base (SE(3) task,
# 3-D plane wall): the same run, the same metrics to 1e-9 (test/test_urdf_planar_runs.py).
#   space-docking simulate space_robot_urdf_control1 --out out/c1_urdf
scenario:
  ros__parameters:
    description: "Control 1 of space_robot_control1 with the space robot read from its URDF on a free-flyer base: reproduces the planar run."
    namespace: space_robot
    include: [space_robot_urdf.yaml]
    nodes: [plant_simulator, apm_control1]

/**/plant_simulator:
  ros__parameters:
    # base_x, base_y, base_z, base_qx, base_qy, base_qz, base_qw, arm1, arm2, hand
    initial_positions: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
                        0.7853981633974483, -1.5707963267948966, 0.0]
    dt: 0.01
    substeps: 1
    duration: 60.0
    wall:
      point: [7.449747468305834, -1.7071067811865475, 0.0]   # = the target [m]
      normal: [-1.0, 1.0, 0.0]                                # towards the robot

/**/apm_control1:
  ros__parameters:
    target:   # (x, y, z, qx, qy, qz, qw): yaw -45 deg about z
      pose: [7.449747468305834, -1.7071067811865475, 0.0,
             0.0, 0.0, -0.3826834323650898, 0.9238795325112867]
    gains:              # Table 2, manipulator; kd: 3 linear, 3 angular
      kp: 180.0
      ktheta: 180.0
      kd: [200.0, 200.0, 200.0, 200.0, 200.0, 200.0]
      ep_max: 0.1
      etheta_max: 0.1
