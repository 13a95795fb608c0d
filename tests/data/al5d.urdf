<?xml version="1.0" ?>
<!-- The kinematics of the Lynxmotion AL5D as the Robotics Toolbox for Python ships it
     (rtb-data 2.0.0, MIT licence: rtbdata/xacro/lynxmotion_al5d_description/urdf/
     al5d_robot.urdf, https://github.com/petercorke/roboticstoolbox-python): its links
     without their visuals and inertias, its joints as written (pi as 3.141592653,
     pi/2 as 1.570796325). -->
<robot name="AL5D" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <link name="base"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="link3"/>
  <link name="link4"/>

  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin rpy="0 3.141592653 0" xyz="0 0 0.06858"/>
    <axis xyz="0 0 1"/>
    <!-- This is descibed in child frame -->
    <limit effort="1000.0" lower="-1.570796325" upper="1.570796325" velocity="0"/>
  </joint>

  <joint name="j2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin rpy="0 1.570796325 -1.570796325" xyz="0.002 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- This is descibed in child frame -->
    <limit effort="1000.0" lower="-1.570796325" upper="1.570796325" velocity="0"/>
  </joint>

  <joint name="j3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin rpy="0 3.141592653 1.570796325" xyz="0.14679 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- This is descibed in child frame -->
    <limit effort="1000.0" lower="-1.570796325" upper="1.570796325" velocity="0"/>
  </joint>

  <joint name="j4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin rpy="3.141592653 0 1.570796325" xyz="0.17751 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="1000.0" lower="-1.570796325" upper="1.570796325" velocity="0"/>
  </joint>
</robot>
