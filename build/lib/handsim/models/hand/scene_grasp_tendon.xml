<!-- Scene for the grasps, with the tendon-coupled hand (hand_tendon.xml): the hand, a table whose top is at z = 0, lights, and an object.
     Grasp scenarios replace the body "object" by one built with trimesh from their [object] table. -->
<mujoco model="hand grasp scene (tendon coupling)">
  <include file="hand_tendon.xml"/>

  <compiler angle="radian"/>
  <!-- noslip: MuJoCo's soft friction constraints let a held object creep under loads inside its
       friction cones (a pinched sphere turned slowly about the line between the pads); the noslip
       post-solver suppresses that creep, which real static friction does not have (MuJoCo docs,
       "Contact slippage"). docs/grasping.md measures what it changes. -->
  <option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="10" noslip_iterations="10"/>

  <statistic center="0 0 0.1" extent="0.35"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="120" elevation="-20" offwidth="640" offheight="480"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="64" height="384"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.05"/>
    <material name="wood" rgba="0.55 0.4 0.28 1"/>
  </asset>

  <worldbody>
    <light name="key" pos="0.2 -0.4 0.8" dir="-0.2 0.4 -0.8" directional="true"/>
    <!-- the floor catches what falls off the table -->
    <geom name="floor" type="plane" pos="0 0 -0.3" size="1 1 0.01" material="grid" contype="1" conaffinity="2"/>
    <geom name="table" type="box" pos="0 0 -0.02" size="0.3 0.3 0.02" material="wood" contype="1" conaffinity="2"
          friction="0.8 0.005 0.0001"/>
    <body name="object" pos="0 0 0.03">
      <freejoint name="object_free"/>
      <geom name="object" type="cylinder" size="0.03 0.06" euler="1.5708 0 0" mass="0.2" contype="1" conaffinity="3"
            priority="1" condim="4" friction="1 0.005 0.0001" rgba="0.2 0.6 0.3 1"/>
    </body>
    <camera name="front" pos="0.45 -0.35 0.3" xyaxes="0.6 0.8 0 -0.3 0.22 0.93"/>
    <camera name="side" pos="0.0 -0.45 0.1" xyaxes="1 0 0 0 0 1" fovy="30"/>
    <!-- along the cylinder's axis, a little from the front: the thumb opposing the fingers; it turns to the object -->
    <camera name="opposition" pos="0.14 -0.40 0.17" mode="targetbodycom" target="object" fovy="42"/>
  </worldbody>
</mujoco>
