<?xml version="1.0"?>
<!--
  mta6: the six-joint wind-tunnel arm (MTA) of the thesis, Section 4.1.

  From the thesis (kept exactly, so that the 2-DOF elbow_2dof model is a special case):
    Table 10 position and velocity limits of the six joints (radians, rad/s here; the
      acceleration limits are model parameters, model.limits.max_acceleration, as a URDF
      has no field for them). No effort limits are given: effort="0" means none.
    Table 9: the forearm (link 1: m1 = 10.395 kg, l1 = 1.354 m, lc1 = 0.845 m,
      I1 = 1.598 kg m^2 about its mass centre and the pitch axis) and the link with the
      sting (link 2: m2 = 2.355 kg, l2 = 0.808 m, lc2 = 0.161 m, I2 = 0.095 kg m^2).
    The wind-tunnel model (Table 9's time-varying payload me, lce, Ie, delta_e) is NOT in
      this file: the mta6 model kind adds it to the sting's body at every evaluation from
      the model.payload.* parameters (space_docking/models/mta6.py).

  ASSUMPTIONS (the thesis does not give these; plausible for a wind-tunnel arm, replace freely):
    A1 World axes: z up, gravity 9.81 m/s^2 along -z (model.gravity). The base is fixed.
    A2 Kinematic order: torso_yaw (about z) -> shoulder_pitch (about x) -> elbow_roll (about
       the upper arm's axis, y) -> elbow_pitch (about x) -> wrist_pitch (about x) ->
       wrist_roll (about the sting's axis, y). The elbow roll sits at the elbow, before the
       elbow pitch, so that rolling it turns the whole elbow-wrist plane: at elbow_roll = 0
       the plane is vertical (the y-z plane, joint axes horizontal, gravity in the plane), at
       elbow_roll = -90 deg it is horizontal (joint axes vertical, gravity along them).
       Table 10's elbow roll range (-249.4 .. 69.3 deg) excludes +90 deg, hence -90.
       Joint names, q and tau follow this kinematic order (it differs from Table 10's
       listing order only in elbow_roll before elbow_pitch).
    A3 Zero angles: torso yaw 0 faces +y; shoulder pitch 0 holds the upper arm horizontal
       along +y; elbow pitch 0 continues the forearm along the upper arm (+y), positive
       raising it (rotation about +x turns +y towards +z), as q1 of elbow_2dof (Eq. 88);
       wrist pitch is q2 of elbow_2dof; wrist roll 0 keeps the sting's offset plane in the
       elbow-wrist plane.
    A4 Geometry: base to shoulder 1.20 m (torso), upper arm 1.00 m (shoulder to elbow);
       roll joints without offsets (elbow roll at the elbow pitch, wrist roll at the wrist
       pitch: the housings between them are massless).
    A5 Masses: torso 40 kg (mass centre 0.6 m up, inertia 3.0 / 3.0 / 0.8 kg m^2), upper arm
       15 kg (mass centre 0.5 m out, 1.3 / 0.08 / 1.3 kg m^2 about x / y / z).
    A6 Axial inertias (about the link's own axis, y): forearm 0.08, sting 0.01 kg m^2; the
       transverse ones (x and z) are Table 9's I1 and I2.
    A7 The task frame wind_tunnel_model: on the sting's axis at the model's nominal mass
       centre, 0.186 m (Table 9's lce) beyond the sting tip; its attitude is the sting's.
-->
<robot name="mta6">
  <link name="base_link"/>

  <joint name="torso_yaw" type="revolute">
    <parent link="base_link"/>
    <child link="torso"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- Table 10: -93.0 .. 96.2 deg, 200 deg/s -->
    <limit lower="-1.6231562043547265" upper="1.6790067404185451" velocity="3.490658503988659" effort="0"/>
  </joint>
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.6" rpy="0 0 0"/>
      <mass value="40.0"/>
      <inertia ixx="3.0" ixy="0" ixz="0" iyy="3.0" iyz="0" izz="0.8"/>
    </inertial>
  </link>

  <joint name="shoulder_pitch" type="revolute">
    <parent link="torso"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 1.2" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <!-- Table 10: -55.5 .. 89.4 deg, 120 deg/s -->
    <limit lower="-0.9686577348568529" upper="1.5603243512829308" velocity="2.0943951023931953" effort="0"/>
  </joint>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0 0.5 0" rpy="0 0 0"/>
      <mass value="15.0"/>
      <inertia ixx="1.3" ixy="0" ixz="0" iyy="0.08" iyz="0" izz="1.3"/>
    </inertial>
  </link>

  <joint name="elbow_roll" type="revolute">
    <parent link="upper_arm"/>
    <child link="elbow_housing"/>
    <origin xyz="0 1.0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <!-- Table 10: -249.4 .. 69.3 deg, 320 deg/s -->
    <limit lower="-4.352851154473858" upper="1.2095131716320704" velocity="5.585053606381854" effort="0"/>
  </joint>
  <link name="elbow_housing"/>

  <joint name="elbow_pitch" type="revolute">
    <parent link="elbow_housing"/>
    <child link="forearm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <!-- Table 10: -90.3 .. 184.5 deg, 197 deg/s -->
    <limit lower="-1.5760323145508794" upper="3.220132469929538" velocity="3.4382986264288293" effort="0"/>
  </joint>
  <link name="forearm">
    <!-- Table 9 link 1 -->
    <inertial>
      <origin xyz="0 0.845 0" rpy="0 0 0"/>
      <mass value="10.395"/>
      <inertia ixx="1.598" ixy="0" ixz="0" iyy="0.08" iyz="0" izz="1.598"/>
    </inertial>
  </link>

  <joint name="wrist_pitch" type="revolute">
    <parent link="forearm"/>
    <child link="wrist_housing"/>
    <origin xyz="0 1.354 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <!-- Table 10: -180.4 .. -0.6 deg, 280 deg/s -->
    <limit lower="-3.1485739705977704" upper="-0.010471975511965976" velocity="4.886921905584122" effort="0"/>
  </joint>
  <link name="wrist_housing"/>

  <joint name="wrist_roll" type="revolute">
    <parent link="wrist_housing"/>
    <child link="sting"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <!-- Table 10: -354.4 .. 370.2 deg, 499 deg/s -->
    <limit lower="-6.185446869067904" upper="6.461208890883007" velocity="8.709192967451704" effort="0"/>
  </joint>
  <link name="sting">
    <!-- Table 9 link 2 (the sting included) -->
    <inertial>
      <origin xyz="0 0.161 0" rpy="0 0 0"/>
      <mass value="2.355"/>
      <inertia ixx="0.095" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.095"/>
    </inertial>
  </link>

  <joint name="sting_tip_mount" type="fixed">
    <parent link="sting"/>
    <child link="sting_tip"/>
    <origin xyz="0 0.808 0" rpy="0 0 0"/>
  </joint>
  <link name="sting_tip"/>

  <joint name="wind_tunnel_model_mount" type="fixed">
    <parent link="sting_tip"/>
    <child link="wind_tunnel_model"/>
    <origin xyz="0 0.186 0" rpy="0 0 0"/>
  </joint>
  <link name="wind_tunnel_model"/>
</robot>
