<?xml version="1.0"?>
<!--
  Universal Robots UR5 (CB3) arm (6-DOF) for armbench.

  Kinematics: Universal Robots' published standard Denavit-Hartenberg parameters of the UR5
  (universal-robots.com, "DH Parameters for calculations of kinematics and dynamics"; CB3 manual
  Table C.3, "UR5 serie 3"): d = (0.089159, 0, 0, 0.10915, 0.09465, 0.0823) m,
  a = (0, -0.425, -0.39225, 0, 0, 0) m, alpha = (pi/2, 0, 0, pi/2, -pi/2, 0). Link i's URDF frame is
  DH frame i-1 turned by joint i about its z; joint i+1's origin in it is Trans_z(d_i) Trans_x(a_i)
  Rot_x(alpha_i): xyz = (a_i, 0, d_i), rpy = (alpha_i, 0, 0). tool0 is DH frame 6.

  Dynamics: UR's published link masses (3.7, 8.393, 2.275, 1.219, 1.219, 0.1879) kg and centres
  of mass (in DH frame i, same page). Each inertial element therefore has the pose of DH frame i
  in the link frame, composed with the centre of mass: origin = (a_i, 0, d_i) + Rot_x(alpha_i) c_i,
  rpy = (alpha_i, 0, 0). UR publishes no inertia tensors for the UR5: each link is a uniform solid
  cylinder about its centre of mass (radius 0.06 m; lengths 0.15, 0.425, 0.39225, 0.12, 0.12 m;
  the last link 0.0375 m x 0.0345 m), the approximation ROS-Industrial's ur_description uses.
  Position limits +-2 pi, |dq| <= 3.15 rad/s and efforts (150, 150, 150, 28, 28, 28) N m as in
  ur_description (UR's data sheet: 180 deg/s per joint).

  Visuals and collisions are omitted: armbench has no contact.
-->
<robot name="ur5">
  <link name="base_link"/>
  <joint name="shoulder_pan_joint" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.15" effort="150"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <!-- DH frame 1 with the centre of mass (0, -0.02561, 0.00193) m given in it. -->
      <origin xyz="0.0 -0.00193 0.063549" rpy="1.5707963267948966 0 0"/>
      <mass value="3.7"/>
      <inertia ixx="0.0102675" ixy="0" ixz="0" iyy="0.00666" iyz="0" izz="0.0102675"/>
    </inertial>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <origin xyz="0.0 0 0.089159" rpy="1.5707963267948966 0 0"/>
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.15" effort="150"/>
  </joint>
  <link name="upper_arm_link">
    <inertial>
      <!-- DH frame 2 with the centre of mass (0.2125, 0, 0.11336) m given in it. -->
      <origin xyz="-0.2125 0.0 0.11336" rpy="0 0 0"/>
      <mass value="8.393"/>
      <inertia ixx="0.0151074" ixy="0" ixz="0" iyy="0.133885835417" iyz="0" izz="0.133885835417"/>
    </inertial>
  </link>
  <joint name="elbow_joint" type="revolute">
    <origin xyz="-0.425 0 0.0" rpy="0 0 0"/>
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.15" effort="150"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <!-- DH frame 3 with the centre of mass (0.15, 0, 0.0265) m given in it. -->
      <origin xyz="-0.24225 0.0 0.0265" rpy="0 0 0"/>
      <mass value="2.275"/>
      <inertia ixx="0.004095" ixy="0" ixz="0" iyy="0.031216803516" iyz="0" izz="0.031216803516"/>
    </inertial>
  </link>
  <joint name="wrist_1_joint" type="revolute">
    <origin xyz="-0.39225 0 0.0" rpy="0 0 0"/>
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.15" effort="28"/>
  </joint>
  <link name="wrist_1_link">
    <inertial>
      <!-- DH frame 4 with the centre of mass (0, -0.0018, 0.01634) m given in it. -->
      <origin xyz="0.0 -0.01634 0.10735" rpy="1.5707963267948966 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.0025599" ixy="0" ixz="0" iyy="0.0025599" iyz="0" izz="0.0021942"/>
    </inertial>
  </link>
  <joint name="wrist_2_joint" type="revolute">
    <origin xyz="0.0 0 0.10915" rpy="1.5707963267948966 0 0"/>
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.15" effort="28"/>
  </joint>
  <link name="wrist_2_link">
    <inertial>
      <!-- DH frame 5 with the centre of mass (0, 0.0018, 0.01634) m given in it. -->
      <origin xyz="0.0 0.01634 0.09285" rpy="-1.5707963267948966 0 0"/>
      <mass value="1.219"/>
      <inertia ixx="0.0025599" ixy="0" ixz="0" iyy="0.0025599" iyz="0" izz="0.0021942"/>
    </inertial>
  </link>
  <joint name="wrist_3_joint" type="revolute">
    <origin xyz="0.0 0 0.09465" rpy="-1.5707963267948966 0 0"/>
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.15" effort="28"/>
  </joint>
  <link name="wrist_3_link">
    <inertial>
      <!-- DH frame 6 with the centre of mass (0, 0, -0.001159) m given in it. -->
      <origin xyz="0.0 0.0 0.081141" rpy="0 0 0"/>
      <mass value="0.1879"/>
      <inertia ixx="8.4695925e-05" ixy="0" ixz="0" iyy="8.4695925e-05" iyz="0" izz="0.000132117187"/>
    </inertial>
  </link>
  <joint name="wrist_3_link-tool0_fixed_joint" type="fixed">
    <origin xyz="0 0 0.0823" rpy="0 0 0"/>
    <parent link="wrist_3_link"/>
    <child link="tool0"/>
  </joint>
  <!-- DH frame 6 (the flange): massless, merged into wrist_3_link. -->
  <link name="tool0"/>
</robot>
