# The seed's planar space robot (Table 1) as a URDF (config/space_robot_planar.urdf) on a
# free-flyer base: the same robot as space_robot.yaml, described the way any robot is
# brought in (model.name: urdf). Started in the plane it stays there and reproduces the
# planar model's runs (test/test_urdf_planar_runs.py).
/**:
  ros__parameters:
    model:
      name: urdf
      urdf: package://space_docking/config/space_robot_planar.urdf
      base: free_flyer
      end_effector_frame: hand_tip
