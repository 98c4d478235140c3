<?xml version="1.0"?>
<!-- sirts : written by ftarm-kinematics. Lengths in m, angles in rad, masses in kg, inertias in kg m^2 about the centre of mass. effort = N*Kc*K*Vmax (joint torque at full amplifier input) where the actuator is known, else 0; velocity 0 = not specified (the ftarm robot file has no speed limits); dynamics = joint-side viscous N^2*Fv and Coulomb N*Fs friction. -->
<robot name="sirts">
  <link name="base_link"/>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="6"/>
      <inertia ixx="0.06" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.04"/>
    </inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.705" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="3.141592653589793" effort="84" velocity="0"/>
    <dynamics damping="2.8800000000000003" friction="0.24"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.1675 0 0" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.0374" iyz="0" izz="0.0374"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0" rpy="1.5707963267948963 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.2617993877991494" upper="1.3962634015954636" effort="84" velocity="0"/>
    <dynamics damping="2.8800000000000003" friction="0.24"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.165 0 0" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.0025" ixy="0" ixz="0" iyy="0.0227" iyz="0" izz="0.0227"/>
    </inertial>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.335 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.8325957145940461" upper="1.8325957145940461" effort="84" velocity="0"/>
    <dynamics damping="2.8800000000000003" friction="0.24"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 -0.03 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0012" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0012"/>
    </inertial>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.33 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.6108652381980153" upper="3.4033920413889427" effort="28.000000000000004" velocity="0"/>
    <dynamics damping="0.64" friction="0.08"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.0008" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 -0.1 0" rpy="1.5707963267948963 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="21" velocity="0"/>
    <dynamics damping="0.36000000000000004" friction="0.06"/>
  </joint>
  <link name="tool"/>
  <joint name="tool_joint" type="fixed">
    <parent link="link5"/>
    <child link="tool"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
