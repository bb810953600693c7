<!-- Scene for the paper's finger: includes the robot and adds floor, lights and a camera. -->
<mujoco model="finger scene">
  <include file="finger.xml"/>

  
  <option timestep="0.002" integrator="implicitfast"/>

  <statistic center="0.05 0 0.11" extent="0.15"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="90" elevation="-15" offwidth="640" offheight="480"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="64" height="384"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" width="512"
             height="512" mark="edge" markrgb="0.8 0.8 0.8"/>
    <material name="grid" texture="grid" texrepeat="20 20" reflectance="0.1"/>
  </asset>

  <worldbody>
    <light name="key" pos="0.05 -0.3 0.5" dir="0 0.5 -1" directional="true"/>
    <geom name="floor" type="plane" size="0.5 0.5 0.01" material="grid"/>
    <camera name="side" pos="0.05 -0.32 0.1" xyaxes="1 0 0 0 0 1"/>
  </worldbody>
</mujoco>
