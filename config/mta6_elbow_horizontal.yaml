# The six-joint arm (config/mta6.yaml) reduced to the 2-DOF elbow, horizontal plane: torso yaw,
# shoulder pitch and wrist roll locked at 0 deg, elbow roll at -90.0 deg; elbow pitch and wrist
# pitch move as elbow_2dof (orientation horizontal) does, to round-off (test_mta6.py checks it).
/**:
  ros__parameters:
    model:
      name: mta6
      urdf: package://space_docking/config/mta6.urdf
      gravity: 9.81                  # [m/s^2], along the world's -z
      actuated_joints: [elbow_pitch, wrist_pitch]
      locked_positions: [0.0, 0.0, -90.0, 0.0]   # [deg] torso_yaw, shoulder_pitch, elbow_roll, wrist_roll
      end_effector_frame: wind_tunnel_model   # the model's centre on the sting's axis
      payload:                       # Table 9; x(t) = x + x_amplitude sin(angular_frequency t + phase)
        link: sting                  # the URDF link carrying it
        frame: sting_tip             # lce from its origin, de from its y axis towards z
        mass: 2.355                  # me [kg]
        mass_amplitude: 2.268        # [kg]
        com: 0.186                   # lce [m]
        com_amplitude: 0.019         # [m]
        com_reference: tip           # tip (payload.frame) or joint2 (payload.link's origin)
        inertia: 0.1295              # Ie about its mass centre, every axis [kg m^2]
        inertia_amplitude: 0.1247    # [kg m^2]
        offset_angle: -10.0          # de [deg]
        offset_angle_amplitude: 5.0  # [deg]
        angular_frequency: 1.0       # [rad/s]
        phase: 0.0                   # [rad]
      limits:
        # Table 10 [deg/s^2], kinematic order (position and velocity limits: in the URDF)
        max_acceleration: [359.5, 279.6, 799.0, 253.5, 479.4, 2929.6]
        position_min: []             # [deg], empty: the URDF's (Table 10)
        position_max: []
