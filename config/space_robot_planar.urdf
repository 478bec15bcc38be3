<?xml version="1.0"?>
<!-- The free-floating planar space robot of Matsuzaki, Ichiyanagi & Yoshida, Table 1, as a URDF:
     the body (1500 kg, 1500 kg m^2, 3 m), arm 1 and arm 2 (50 kg, 30 kg m^2, 3 m) and the hand
     (15 kg, 10 kg m^2, 1 m), revolute joints about z, the motion in the x-y plane.
     The same geometry as space_docking.models.planar_chain: every mass centre at mid-length,
     joint 1 on the body's x axis 1.5 m (lengths[0] / 2) from the body's mass centre, joint k+1
     at the tip of link k, the hand endpoint (frame hand_tip) at the tip of the hand.
     Out-of-plane moments of inertia are not in Table 1; they are chosen (ixx = iyy = izz) and do
     not enter a motion that stays in the plane (no products of inertia).
     The <visual> shapes are for viewers only (~/markers, RViz): the body a 3 x 3 m box, the
     arms and the hand cylinders of their lengths along their x axes; their thickness (0.18 m,
     radius 0.09 m: 3 % of the longest body, as space_docking/sim/scene.py draws the planar
     plant) is a drawing choice, not in Table 1.
     Use: model.name: urdf, model.urdf: package://space_docking/config/space_robot_planar.urdf,
     model.base: free_flyer (or planar), model.end_effector_frame: hand_tip. -->
<robot name="space_robot_planar">
  <link name="body">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1500.0"/>
      <inertia ixx="1500.0" iyy="1500.0" izz="1500.0" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="3.0 3.0 0.18"/></geometry>
    </visual>
  </link>
  <link name="arm1">
    <inertial>
      <origin xyz="1.5 0 0" rpy="0 0 0"/>
      <mass value="50.0"/>
      <inertia ixx="30.0" iyy="30.0" izz="30.0" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="1.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.09" length="3.0"/></geometry>
    </visual>
  </link>
  <link name="arm2">
    <inertial>
      <origin xyz="1.5 0 0" rpy="0 0 0"/>
      <mass value="50.0"/>
      <inertia ixx="30.0" iyy="30.0" izz="30.0" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="1.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.09" length="3.0"/></geometry>
    </visual>
  </link>
  <link name="hand">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="15.0"/>
      <inertia ixx="10.0" iyy="10.0" izz="10.0" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.09" length="1.0"/></geometry>
    </visual>
  </link>
  <link name="hand_tip"/>
  <joint name="arm1_joint" type="revolute">
    <parent link="body"/>
    <child link="arm1"/>
    <origin xyz="1.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000.0" velocity="10.0"/>
  </joint>
  <joint name="arm2_joint" type="revolute">
    <parent link="arm1"/>
    <child link="arm2"/>
    <origin xyz="3.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000.0" velocity="10.0"/>
  </joint>
  <joint name="hand_joint" type="revolute">
    <parent link="arm2"/>
    <child link="hand"/>
    <origin xyz="3.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000.0" velocity="10.0"/>
  </joint>
  <joint name="hand_tip_joint" type="fixed">
    <parent link="hand"/>
    <child link="hand_tip"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
