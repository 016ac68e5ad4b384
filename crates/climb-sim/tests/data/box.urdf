<?xml version="1.0"?>
<!-- A 1 kg, 0.2 m cube with a contact pad frame at the centre of its bottom face (z_pad = +z_box,
     the pad normal pointing into the body). Used by the simulator's analytic tests. -->
<robot name="box">
  <link name="box">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0066666667" ixy="0" ixz="0" iyy="0.0066666667" iyz="0" izz="0.0066666667"/>
    </inertial>
  </link>
  <link name="pad"/>
  <joint name="pad_joint" type="fixed">
    <parent link="box"/>
    <child link="pad"/>
    <origin xyz="0 0 -0.1" rpy="0 0 0"/>
  </joint>
</robot>
