<?xml version="1.0"?>
<!-- climb test robot: a branched tree mixing prismatic, revolute (aligned and unaligned axes),
     continuous and fixed joints, with non-diagonal inertias and offset CoMs. Joint names are
     deliberately not in document order (the loader sorts children by joint name). -->
<robot name="branched_prismatic">
  <material name="blue"><color rgba="0 0 1 1"/></material>
  <link name="torso">
    <inertial>
      <origin xyz="0.01 -0.02 0.03" rpy="0.1 0.2 0.3"/>
      <mass value="3.0"/>
      <inertia ixx="0.05" ixy="0.001" ixz="-0.002" iyy="0.06" iyz="0.003" izz="0.07"/>
    </inertial>
    <visual><geometry><mesh filename="package://nowhere/torso.stl" scale="1 1 1"/></geometry></visual>
  </link>
  <!-- branch b (written first, sorted second) -->
  <joint name="b_slide" type="prismatic">
    <parent link="torso"/>
    <child link="b_carriage"/>
    <origin xyz="-0.2 0.1 0" rpy="0 0.3 0"/>
    <axis xyz="1 1 0"/>
    <limit lower="-0.2" upper="0.3" effort="50" velocity="1"/>
    <dynamics damping="1.5"/>
  </joint>
  <link name="b_carriage">
    <inertial>
      <origin xyz="0.02 0 0.01"/>
      <mass value="0.8"/>
      <inertia ixx="0.002" ixy="0.0001" ixz="0" iyy="0.003" iyz="0" izz="0.0025"/>
    </inertial>
  </link>
  <joint name="b_wheel" type="continuous">
    <parent link="b_carriage"/>
    <child link="b_disc"/>
    <origin xyz="0 0 0.1" rpy="0.5 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="b_disc">
    <inertial>
      <origin xyz="0 0.01 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0018"/>
    </inertial>
  </link>
  <!-- branch a -->
  <joint name="a_hip" type="revolute">
    <parent link="torso"/>
    <child link="a_thigh"/>
    <origin xyz="0.2 0 -0.05" rpy="0 0 0.4"/>
    <axis xyz="0.3 -0.5 0.8"/>
    <limit lower="-1.5" upper="1.5" effort="20" velocity="6"/>
  </joint>
  <link name="a_thigh">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0.2 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.01" ixy="0.0002" ixz="0.0001" iyy="0.011" iyz="-0.0003" izz="0.002"/>
    </inertial>
  </link>
  <joint name="a_knee_slide" type="prismatic">
    <parent link="a_thigh"/>
    <child link="a_shin"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="0.1" effort="100" velocity="0.5"/>
  </joint>
  <link name="a_shin">
    <inertial>
      <origin xyz="0 0.01 -0.1"/>
      <mass value="0.6"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <joint name="a_ankle" type="revolute">
    <parent link="a_shin"/>
    <child link="a_foot"/>
    <origin xyz="0 0 -0.2" rpy="0 0.1 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.8" upper="0.8" effort="5" velocity="6"/>
  </joint>
  <link name="a_foot">
    <inertial>
      <origin xyz="0.03 0 -0.01"/>
      <mass value="0.3"/>
      <inertia ixx="0.0003" ixy="0" ixz="0.00002" iyy="0.0006" iyz="0" izz="0.0007"/>
    </inertial>
  </link>
  <joint name="a_sole_joint" type="fixed">
    <parent link="a_foot"/>
    <child link="a_sole"/>
    <origin xyz="0.05 0 -0.03" rpy="0 -1.5708 0"/>
  </joint>
  <link name="a_sole">
    <inertial>
      <origin xyz="0 0 0.01"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.00015"/>
    </inertial>
  </link>
  <!-- a fixed sensor mast with a moving child: exercises merging through fixed joints -->
  <joint name="c_mast" type="fixed">
    <parent link="torso"/>
    <child link="c_mast_link"/>
    <origin xyz="0 0 0.2" rpy="0 0 1.0"/>
  </joint>
  <link name="c_mast_link">
    <inertial>
      <origin xyz="0 0 0.05"/>
      <mass value="0.2"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="c_pan" type="revolute">
    <parent link="c_mast_link"/>
    <child link="c_head"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="2" velocity="3"/>
  </joint>
  <link name="c_head">
    <inertial>
      <origin xyz="0.02 0 0.02"/>
      <mass value="0.25"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.00025" iyz="0" izz="0.0002"/>
    </inertial>
  </link>
  <gazebo><plugin name="p" filename="libnothing.so"/></gazebo>
</robot>
