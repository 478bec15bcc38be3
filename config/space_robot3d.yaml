# The 3-D reference study's robot: a Franka Emika Panda (config/robots/panda/, Apache-2.0,
# vendored with its NOTICE) mounted on a free-floating spacecraft body of 2,540 kg (the mass
# of ETS-VII's chaser satellite), the body taken as a uniform 2.6 x 2.3 x 2.2 m box whose top
# face carries the arm's base link (panda_link0): its mass centre 1.1 m below panda_link0,
# Ixx = m (2.3^2 + 2.2^2) / 12, Iyy = m (2.6^2 + 2.2^2) / 12, Izz = m (2.6^2 + 2.3^2) / 12.
# The fingers are locked (open at 0 m); the docking point is the tool centre point
# panda_hand_tcp (0.1034 m beyond the hand flange). No gravity (in orbit).
# Shared by the plant and every controller's own model (values under /**).
/**:
  ros__parameters:
    model:
      name: urdf
      urdf: package://space_docking/config/robots/panda/panda.urdf
      base: free_flyer
      end_effector_frame: panda_hand_tcp
      actuated_joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4,
                        panda_joint5, panda_joint6, panda_joint7]
      base_body:
        mass: 2540.0                        # [kg]
        inertia: [2144.0, 2455.0, 2551.0]   # ixx, iyy, izz about its mass centre [kg m^2]
        com: [0.0, 0.0, -1.1]               # in panda_link0's frame [m]
