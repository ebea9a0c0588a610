<?xml version='1.0' encoding='UTF-8'?>
<robot name="kr210_r2700">
  <link name="base_link">
    <visual name="foot">
      <geometry>
        <box size="0.65 0.65 0.2"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.1" rpy="0.0 -0.0 0.0"/>
      <material name="base"/>
    </visual>
  </link>
  <link name="link_1">
    <inertial>
      <origin xyz="0.15 0.0 0.4" rpy="0.0 -0.0 0.0"/>
      <mass value="320.0"/>
      <inertia ixx="20.3" ixy="0.0" ixz="0.0" iyy="20.3" iyz="0.0" izz="14.4"/>
    </inertial>
    <visual name="housing">
      <geometry>
        <cylinder radius="0.20800000000000002" length="0.312"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="-0.0 -0.0 -1.5707963267948966"/>
      <material name="joint"/>
    </visual>
    <visual name="offset_d">
      <geometry>
        <cylinder radius="0.156" length="0.675"/>
      </geometry>
      <origin xyz="0.0 0.0 0.3375" rpy="-0.0 -0.0 -1.5707963267948966"/>
      <material name="arm"/>
    </visual>
    <visual name="length_a">
      <geometry>
        <cylinder radius="0.156" length="0.35000000000000003"/>
      </geometry>
      <origin xyz="0.17500000000000002 0.0 0.675" rpy="-0.0 1.5707963267948966 0.0"/>
      <material name="arm"/>
    </visual>
  </link>
  <link name="link_2">
    <inertial>
      <origin xyz="0.0 -0.5750000000000001 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="170.0"/>
      <inertia ixx="19.7" ixy="0.0" ixz="0.0" iyy="1.9" iyz="0.0" izz="19.7"/>
    </inertial>
    <visual name="housing">
      <geometry>
        <cylinder radius="0.12" length="0.18"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="-0.0 -0.0 -1.5707963267948966"/>
      <material name="joint"/>
    </visual>
    <visual name="length_a">
      <geometry>
        <cylinder radius="0.09" length="1.1500000000000001"/>
      </geometry>
      <origin xyz="3.5208595475486407e-17 -0.5750000000000001 0.0" rpy="1.5707963267948966 1.5707963267948966 0.0"/>
      <material name="arm"/>
    </visual>
  </link>
  <link name="link_3">
    <inertial>
      <origin xyz="0.02 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="180.0"/>
      <inertia ixx="3.5" ixy="0.0" ixz="0.0" iyy="3.5" iyz="0.0" izz="5.6"/>
    </inertial>
    <visual name="housing">
      <geometry>
        <cylinder radius="0.16000000000000003" length="0.24"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="-0.0 -0.0 -1.5707963267948966"/>
      <material name="joint"/>
    </visual>
    <visual name="length_a">
      <geometry>
        <cylinder radius="0.12" length="0.041"/>
      </geometry>
      <origin xyz="0.0205 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0"/>
      <material name="arm"/>
    </visual>
  </link>
  <link name="link_4">
    <inertial>
      <origin xyz="0.0 0.0 0.7000000000000001" rpy="0.0 -0.0 0.0"/>
      <mass value="90.0"/>
      <inertia ixx="11.1" ixy="0.0" ixz="0.0" iyy="11.1" iyz="0.0" izz="0.65"/>
    </inertial>
    <visual name="housing">
      <geometry>
        <cylinder radius="0.096" length="0.144"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="-0.0 -0.0 -1.5707963267948966"/>
      <material name="joint"/>
    </visual>
    <visual name="offset_d">
      <geometry>
        <cylinder radius="0.072" length="1.2"/>
      </geometry>
      <origin xyz="0.0 0.0 0.6" rpy="-0.0 -0.0 -1.5707963267948966"/>
      <material name="arm"/>
    </visual>
  </link>
  <link name="link_5">
    <inertial>
      <origin xyz="0.0 0.0 0.05" rpy="0.0 -0.0 0.0"/>
      <mass value="35.0"/>
      <inertia ixx="0.35" ixy="0.0" ixz="0.0" iyy="0.35" iyz="0.0" izz="0.18"/>
    </inertial>
    <visual name="housing">
      <geometry>
        <cylinder radius="0.08000000000000002" length="0.12"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="-0.0 -0.0 -1.5707963267948966"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="link_6">
    <inertial>
      <origin xyz="0.0 0.0 0.19" rpy="0.0 -0.0 0.0"/>
      <mass value="8.0"/>
      <inertia ixx="0.015" ixy="0.0" ixz="0.0" iyy="0.015" iyz="0.0" izz="0.026"/>
    </inertial>
    <visual name="housing">
      <geometry>
        <cylinder radius="0.064" length="0.096"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="-0.0 -0.0 -1.5707963267948966"/>
      <material name="joint"/>
    </visual>
    <visual name="offset_d">
      <geometry>
        <cylinder radius="0.048" length="0.215"/>
      </geometry>
      <origin xyz="0.0 0.0 0.1075" rpy="-0.0 -0.0 -1.5707963267948966"/>
      <material name="arm"/>
    </visual>
  </link>
  <link name="flange">
    <visual name="plate">
      <geometry>
        <cylinder radius="0.048" length="0.02"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.01" rpy="-0.0 -0.0 -1.5707963267948966"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="smr"/>
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="15000.0" velocity="1.8325957145940461" lower="-3.2288591161895095" upper="3.2288591161895095"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.35000000000000003 0.0 0.675" rpy="-1.5707963267948966 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="15000.0" velocity="1.7627825445142729" lower="-0.8726646259971648" upper="1.4835298641951802"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="7.041719095097281e-17 -1.1500000000000001 0.0" rpy="0.0 -0.0 -1.5707963267948966"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="10000.0" velocity="1.8675022996339325" lower="-3.6651914291880923" upper="1.361356816555577"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0.041 0.0 0.0" rpy="-1.5707963267948966 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="2000.0" velocity="2.3736477827122884" lower="-6.1086523819801535" upper="6.1086523819801535"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0.0 0.0 1.2" rpy="1.5707963267948966 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="2000.0" velocity="2.251474735072685" lower="-2.138028333693054" upper="2.138028333693054"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0.0 0.0 0.0" rpy="-1.5707963267948966 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="1000.0" velocity="3.595378259108319" lower="-6.1086523819801535" upper="6.1086523819801535"/>
  </joint>
  <joint name="flange_joint" type="fixed">
    <parent link="link_6"/>
    <child link="flange"/>
    <origin xyz="0.0 0.0 0.215" rpy="0.0 -0.0 3.141592653589793"/>
  </joint>
  <joint name="smr_joint" type="fixed">
    <parent link="flange"/>
    <child link="smr"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <material name="arm">
    <color rgba="1.0 0.4 0.0 1.0"/>
  </material>
  <material name="joint">
    <color rgba="0.25 0.25 0.25 1.0"/>
  </material>
  <material name="base">
    <color rgba="0.35 0.35 0.35 1.0"/>
  </material>
</robot>
