<!--
  The paper's three-joint planar finger ("Inverse Kinematics of Robot Fingers with Three Joints
  Using Neural Network", Sec. 3).

  Single source of truth for the finger: link lengths, the DIP/PIP coupling ratio and the joint
  limits are read from this file by ik.Finger.from_mjcf; nothing restates them in Python.

  Geometry: l1 = 0.050 m (MCP -> PIP), l2 = 0.030 m (PIP -> DIP), l3 = 0.025 m (DIP -> tip).
  The finger points along +x at zero angles; all three hinges turn about +y, so positive angles
  flex the finger towards -z and the fingertip moves in the world x-z plane.
  Finger plane frame (eqs. 1-2): origin at the MCP axis, x_f along world +x, y_f along world -z.

  Coupling: DIP = 0.62 * PIP through a joint equality (paper Sec. 3, its ref. [9]).

  Joint ranges [rad] from human active range of motion (Hume et al., "Functional range of motion
  of the joints of the hand", J. Hand Surg. 15A:240-243, 1990; AAOS normal values):
    MCP  -20 deg .. 90 deg   = -0.349 .. 1.571
    PIP    0 deg .. 110 deg  =  0     .. 1.920
    DIP    0 deg .. 90 deg   =  0     .. 1.571
  With DIP = 0.62 PIP the coupling, not the DIP range, limits PIP flexion: PIP 110 deg -> DIP 68 deg.

  Gravity: every phalanx has gravcomp="1", so at rest the position actuators see no gravity load
  and the joints settle on their targets (tested in tests/test_finger_physics.py).
-->
<mujoco model="finger">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="finger">
      <joint type="hinge" axis="0 1 0" damping="0.005" armature="0.0001"/>
      <position kp="1.0" kv="0.02" inheritrange="1"/>
      <default class="visual">
        <geom type="capsule" contype="0" conaffinity="0" group="2" density="0" rgba="0.93 0.78 0.66 1"/>
      </default>
      <default class="collision">
        <geom type="capsule" group="3" density="1000" friction="1 0.005 0.0001" condim="4"
              rgba="0.6 0.3 0.3 0.4"/>
      </default>
      <default class="mcp">
        <joint range="-0.349 1.571"/>
      </default>
      <default class="pip">
        <joint range="0 1.920"/>
      </default>
      <default class="dip">
        <joint range="0 1.571"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0.15" childclass="finger">
      <geom name="base_visual" class="visual" type="box" size="0.012 0.012 0.012" pos="-0.014 0 0"
            rgba="0.4 0.4 0.45 1"/>
      <body name="proximal" gravcomp="1">
        <joint name="mcp" class="mcp"/>
        <geom name="proximal_visual" class="visual" size="0.0085" fromto="0 0 0 0.050 0 0"/>
        <geom name="proximal_collision" class="collision" size="0.0085" fromto="0 0 0 0.050 0 0"/>
        <body name="middle" pos="0.050 0 0" gravcomp="1">
          <joint name="pip" class="pip"/>
          <geom name="middle_visual" class="visual" size="0.0075" fromto="0 0 0 0.030 0 0"/>
          <geom name="middle_collision" class="collision" size="0.0075" fromto="0 0 0 0.030 0 0"/>
          <body name="distal" pos="0.030 0 0" gravcomp="1">
            <joint name="dip" class="dip"/>
            <geom name="distal_visual" class="visual" size="0.0065" fromto="0 0 0 0.025 0 0"/>
            <geom name="distal_collision" class="collision" size="0.0065" fromto="0 0 0 0.025 0 0"/>
            <site name="tip" pos="0.025 0 0" size="0.002" rgba="1 0.2 0.2 1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude name="exclude_proximal_distal" body1="proximal" body2="distal"/>
  </contact>

  <equality>
    <!-- DIP = 0.62 * PIP: polycoef (a0 a1 a2 a3 a4) gives dip = a0 + a1*pip + a2*pip^2 + ... -->
    <joint name="dip_coupling" joint1="dip" joint2="pip" polycoef="0 0.62 0 0 0" solref="0.004 1"/>
  </equality>

  <actuator>
    <position name="mcp" joint="mcp" class="finger"/>
    <position name="pip" joint="pip" class="finger"/>
  </actuator>

  <keyframe>
    <key name="straight" qpos="0 0 0" ctrl="0 0"/>
    <key name="curled" qpos="0.6 1.2 0.744" ctrl="0.6 1.2"/>
  </keyframe>
</mujoco>
