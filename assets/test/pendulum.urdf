<?xml version="1.0"?>
<!-- climb test robot: a single pendulum. The base (free-flyer) carries a hinge about y at its
     origin; the bob is a uniform rod of mass m = 0.5 kg, length 2 l = 0.6 m, CoM at
     l = 0.3 m below the hinge: I_yy about the CoM = m (2 l)^2 / 12 = 0.015 kg m^2.
     Analytic: tau = (m l^2 + I_yy) qdd + m g l sin(q) with the base held still. -->
<robot name="pendulum">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
    <visual>
      <geometry><mesh filename="package://pendulum_description/meshes/base.dae"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
    </visual>
  </link>
  <joint name="hinge" type="revolute">
    <parent link="base"/>
    <child link="rod"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.0" upper="3.0" effort="10" velocity="8"/>
    <dynamics damping="0.05" friction="0.0"/>
  </joint>
  <link name="rod">
    <inertial>
      <origin xyz="0 0 -0.3" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.015" ixy="0" ixz="0" iyy="0.015" iyz="0" izz="0.0001"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.3"/>
      <geometry><cylinder radius="0.01" length="0.6"/></geometry>
    </collision>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="rod"/>
    <child link="tip"/>
    <origin xyz="0 0 -0.6" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
  <transmission name="hinge_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="hinge"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="hinge_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <gazebo reference="rod"><material>Gazebo/Red</material></gazebo>
</robot>
