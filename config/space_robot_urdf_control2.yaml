# space_robot_control2.yaml with the robot from its URDF on a free-flyer base (SE(3) task,
# 3-D plane wall): the same run, the same metrics to 1e-9 (test/test_urdf_planar_runs.py).
#   space-docking simulate space_robot_urdf_control2 --out out/c2_urdf
scenario:
  ros__parameters:
    description: "Control 2 of space_robot_control2 with the space robot read from its URDF on a free-flyer base: reproduces the planar run."
    namespace: space_robot
    include: [space_robot_urdf.yaml]
    nodes: [plant_simulator, apm_control2]

/**/plant_simulator:
  ros__parameters:
    initial_positions: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
                        0.7853981633974483, -1.5707963267948966, 0.0]
    dt: 0.01
    substeps: 1
    duration: 120.0
    wall:
      point: [7.449747468305834, -1.7071067811865475, 0.0]
      normal: [-1.0, 1.0, 0.0]

/**/apm_control2:
  ros__parameters:
    target:
      pose: [7.449747468305834, -1.7071067811865475, 0.0,
             0.0, 0.0, -0.3826834323650898, 0.9238795325112867]
    gains:
      kp: 180.0
      ktheta: 180.0
      k1: 180.0
      k3: 180.0
    schedule:
      breakpoints: [0.3536, 1.0607, 1.4142]
      v_max: 0.05
      v_min: 0.0001
      omega_max: 0.0
      omega_min: 0.0
