<?xml version="1.0"?>
<!-- A xacro file, not expanded: the arm is in a macro, the wheels in an included file. -->
<robot name="arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <link name="base">
    <inertial>
      <mass value="12"/>
      <inertia ixx="1.2" ixy="0" ixz="0" iyy="1.2" iyz="0" izz="1.2"/>
    </inertial>
  </link>
  <xacro:macro name="arm_link" params="name mass">
    <link name="${name}">
      <inertial>
        <mass value="${mass}"/>
        <inertia ixx="0.12" ixy="0" ixz="0" iyy="0.12" iyz="0" izz="0.12"/>
      </inertial>
    </link>
  </xacro:macro>
  <xacro:arm_link name="link1" mass="12"/>
  <xacro:include filename="wheels.urdf.xacro"/>
</robot>
