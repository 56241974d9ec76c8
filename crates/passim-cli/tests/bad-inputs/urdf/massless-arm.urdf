<!-- robots/paper-rigid.urdf with link2 given no <inertial>: theta2 moves no mass -->
<!--
  The paper's mobile manipulator as the `rigid` model describes it (docs/model.md §3),
  with the default parameters: m_p = 12 kg, m_1 = 12 kg, m_2 = 2 kg, I_p = 1.2 kg·m²,
  I_1 = I_2 = 0.12 kg·m², I_2a = 0, r = 0.1 m, D = 0.25 m, l1 = l2 = 0.5 m.

  The root frame `base` is the axle midpoint on the ground; the massless wheels sit at
  y = ∓D, at the height r of their radius, with axes +y (a positive wheel rate rolls
  forward). Joint 1 turns link 1 about the vertical at the root's origin; joint 2, at
  height l1, turns link 2 about link 1's −y axis, so that θ2 is link 2's elevation.
  The base's and link 1's Ixx and Iyy never enter (they only turn about z); they are
  set equal to Izz so that each inertia is a rigid body's (I1 + I2 ≥ I3).
-->
<robot name="paper-rigid">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="12"/>
      <inertia ixx="1.2" ixy="0" ixz="0" iyy="1.2" iyz="0" izz="1.2"/>
    </inertial>
  </link>
  <link name="wheel_right"/>
  <link name="wheel_left"/>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="12"/>
      <inertia ixx="0.12" ixy="0" ixz="0" iyy="0.12" iyz="0" izz="0.12"/>
    </inertial>
  </link>
  <link name="link2"/>
  <joint name="wheel_right_joint" type="continuous">
    <parent link="base"/>
    <child link="wheel_right"/>
    <origin xyz="0 -0.25 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="wheel_left_joint" type="continuous">
    <parent link="base"/>
    <child link="wheel_left"/>
    <origin xyz="0 0.25 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="theta1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="100" velocity="10"/>
  </joint>
  <joint name="theta2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="100" velocity="10"/>
  </joint>
</robot>
