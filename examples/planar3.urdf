<?xml version="1.0"?>
<!-- A planar 3-link arm: revolute-z joints, links along x, uniform-rod inertias.
     Gravity must act in the plane of motion: load it with gravity=[0, -9.81, 0]. -->
<robot name="planar3">
  <link name="base_link"/>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="20" velocity="6"/>
  </joint>
  <link name="link1">
    <!-- 0.5 kg, 0.3 m: izz = m L^2 / 12 -->
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="0.00375" iyz="0" izz="0.00375"/>
    </inertial>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="6"/>
  </joint>
  <link name="link2">
    <!-- 0.3 kg, 0.25 m -->
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="5e-5" ixy="0" ixz="0" iyy="0.0015625" iyz="0" izz="0.0015625"/>
    </inertial>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="5" velocity="6"/>
  </joint>
  <link name="link3">
    <!-- 0.2 kg, 0.2 m -->
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="2e-5" ixy="0" ixz="0" iyy="0.000666666666666667" iyz="0"
               izz="0.000666666666666667"/>
    </inertial>
  </link>

  <!-- massless tip frame at the end of link 3 (payloads and drawing) -->
  <joint name="tip_joint" type="fixed">
    <parent link="link3"/>
    <child link="tip"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
