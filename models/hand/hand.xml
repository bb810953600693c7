<!--
  A right humanoid hand: palm, index, middle, ring and little fingers and an opposable thumb.
  The robot only; scene_grasp.xml adds the table, lights and an object.

  Frame: palm down, fingers pointing +x (index on the +y side). The palm is a free, gravity-
  compensated body welded to the mocap body hand_target, so a scenario moves the whole hand
  (approach, lift) by setting mocap_pos, and the palm carries real velocity into the contacts.

  Each finger is a planar MCP-PIP-DIP chain about its own +y axis (flexion towards -z), so its tip
  moves in an x-z plane: the paper's finger, five times. Link lengths are segment-length
  coefficients of hand length after Buchholz, Armstrong and Goldstein, "Anthropometric data for
  describing the kinematics of the human hand", Ergonomics 35(3):261-273, 1992 (proximal, middle,
  distal phalanx), times a hand length HL = 0.19 m:
    index  0.265 0.143 0.097   middle 0.277 0.170 0.108   ring 0.259 0.165 0.107
    little 0.206 0.117 0.093   thumb (metacarpal, proximal, distal) 0.251 0.196 0.158
  Joint ranges [rad], human active range of motion (Hume et al. 1990): MCP -20..90 deg,
  PIP 0..110 deg, DIP 0..90 deg.

  Coupling: DIP = 0.62 PIP in every finger (the paper's lambda, its ref. [9]). The thumb's chain is
  lumped CMC flexion ("thumb_mcp"), MCP ("thumb_pip") and IP ("thumb_dip"); IP = 0.8 MCP is our
  modelling choice (thumb IP follows MCP nearly one to one in a power grasp), not from the paper.
  The thumb is mounted at the palm heel, in the middle (y = 0: opposite the four fingers' force
  centroid, so that its push puts no yaw torque on a grasped bar), pointing back and 20 deg down (level at its -20 deg extension limit, its open pose), so that it flexes down and
  forward under the palm, opposing the fingers in the same family of x-z planes.

  Contacts: Menagerie-style elliptic cones with impratio 10 (in scene_grasp.xml), condim 4 on the
  fingertips and palm (torsional friction); hand geoms collide with each other (contype 2 /
  conaffinity 3), with the object and with the table. MuJoCo leaves out the pairs that touch by
  construction, a body and its parent (phalanx and phalanx, phalanx and palm); no other pair
  touches in the open pose nor when the hand closes fully (tested in tests/test_hand.py).
  Actuators: position servos on every MCP and PIP, kp 3 N m/rad (thumb 4), torque limited to
  1.5 N m (thumb 2 N m); DIPs follow through the equalities. Gravity: gravcomp on every phalanx.
-->
<mujoco model="hand">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="hand">
      <!-- solref 0.004: the hand's own contacts stiff (4 ms, the 2 steps MuJoCo allows), so that
           fingers pressing on fingers or the palm sink < 1 mm; contacts with the object use the
           object's parameters (its geom has priority 1) -->
      <geom contype="2" conaffinity="3" solref="0.004 1"/>
      <default class="visual">
        <geom type="capsule" contype="0" conaffinity="0" group="2" density="0" rgba="0.93 0.78 0.66 1"/>
      </default>
      <default class="collision">
        <geom type="capsule" group="3" density="1000" friction="1 0.005 0.0001" condim="4" rgba="0.6 0.3 0.3 0.4"/>
      </default>
      <default class="fingertip">
        <geom type="capsule" group="3" density="1000" friction="1.2 0.01 0.0002" condim="4" rgba="0.6 0.3 0.3 0.4"/>
      </default>
      <default class="finger">
        <joint type="hinge" axis="0 1 0" damping="0.01" armature="0.0002"/>
        <position kp="3" kv="0.05" inheritrange="1" forcerange="-1.5 1.5"/>
      </default>
      <default class="finger_mcp"><joint type="hinge" axis="0 1 0" damping="0.01" armature="0.0002" range="-0.349 1.571"/></default>
      <default class="finger_pip"><joint type="hinge" axis="0 1 0" damping="0.01" armature="0.0002" range="0 1.920"/></default>
      <default class="finger_dip"><joint type="hinge" axis="0 1 0" damping="0.01" armature="0.0002" range="0 1.571"/></default>
      <default class="thumb">
        <position kp="4" kv="0.07" inheritrange="1" forcerange="-2 2"/>
      </default>
      <default class="thumb_mcp"><joint type="hinge" axis="0 1 0" damping="0.01" armature="0.0002" range="-0.349 1.571"/></default>
      <default class="thumb_pip"><joint type="hinge" axis="0 1 0" damping="0.01" armature="0.0002" range="0 1.571"/></default>
      <default class="thumb_dip"><joint type="hinge" axis="0 1 0" damping="0.01" armature="0.0002" range="0 1.396"/></default>
    </default>
  </default>

  <worldbody>
    <!-- The scenario moves this mocap target; the palm follows through the weld below. A mocap
         body itself has no velocity in the dynamics, so a hand that *is* the mocap body cannot
         drag an object by friction (friction constrains velocities); a welded free palm can. -->
    <body name="hand_target" mocap="true" pos="0 0 0.25"/>
    <body name="palm" pos="0 0 0.25" childclass="hand" gravcomp="1">
      <freejoint name="palm_free"/>
      <geom name="palm_visual" class="visual" type="box" size="0.045 0.038 0.012" rgba="0.9 0.75 0.63 1"/>
      <geom name="palm_collision" class="collision" type="box" size="0.045 0.038 0.012"/>
      <site name="palm_center" pos="0 0 -0.012" size="0.003"/>
      <body name="index_base" pos="0.045 0.027 0.0">
        <body name="index_proximal" gravcomp="1">
          <joint name="index_mcp" class="finger_mcp"/>
          <geom name="index_proximal_visual" class="visual" size="0.009" fromto="0 0 0 0.0504 0 0"/>
          <geom name="index_proximal_collision" class="collision" size="0.009" fromto="0 0 0 0.0504 0 0"/>
          <body name="index_middle" pos="0.0504 0 0" gravcomp="1">
            <joint name="index_pip" class="finger_pip"/>
            <geom name="index_middle_visual" class="visual" size="0.008" fromto="0 0 0 0.0272 0 0"/>
            <geom name="index_middle_collision" class="collision" size="0.008" fromto="0 0 0 0.0272 0 0"/>
            <body name="index_distal" pos="0.0272 0 0" gravcomp="1">
              <joint name="index_dip" class="finger_dip"/>
              <geom name="index_distal_visual" class="visual" size="0.007" fromto="0 0 0 0.0184 0 0"/>
              <geom name="index_distal_collision" class="fingertip" size="0.007" fromto="0 0 0 0.0184 0 0"/>
              <site name="index_tip" pos="0.0184 0 0" size="0.002" rgba="1 0.2 0.2 1"/>
            </body>
          </body>
        </body>
      </body>
      <body name="middle_base" pos="0.047 0.008 0.0">
        <body name="middle_proximal" gravcomp="1">
          <joint name="middle_mcp" class="finger_mcp"/>
          <geom name="middle_proximal_visual" class="visual" size="0.0092" fromto="0 0 0 0.0526 0 0"/>
          <geom name="middle_proximal_collision" class="collision" size="0.0092" fromto="0 0 0 0.0526 0 0"/>
          <body name="middle_middle" pos="0.0526 0 0" gravcomp="1">
            <joint name="middle_pip" class="finger_pip"/>
            <geom name="middle_middle_visual" class="visual" size="0.0082" fromto="0 0 0 0.0323 0 0"/>
            <geom name="middle_middle_collision" class="collision" size="0.0082" fromto="0 0 0 0.0323 0 0"/>
            <body name="middle_distal" pos="0.0323 0 0" gravcomp="1">
              <joint name="middle_dip" class="finger_dip"/>
              <geom name="middle_distal_visual" class="visual" size="0.0072" fromto="0 0 0 0.0205 0 0"/>
              <geom name="middle_distal_collision" class="fingertip" size="0.0072" fromto="0 0 0 0.0205 0 0"/>
              <site name="middle_tip" pos="0.0205 0 0" size="0.002" rgba="1 0.2 0.2 1"/>
            </body>
          </body>
        </body>
      </body>
      <body name="ring_base" pos="0.045 -0.011 0.0">
        <body name="ring_proximal" gravcomp="1">
          <joint name="ring_mcp" class="finger_mcp"/>
          <geom name="ring_proximal_visual" class="visual" size="0.0088" fromto="0 0 0 0.0492 0 0"/>
          <geom name="ring_proximal_collision" class="collision" size="0.0088" fromto="0 0 0 0.0492 0 0"/>
          <body name="ring_middle" pos="0.0492 0 0" gravcomp="1">
            <joint name="ring_pip" class="finger_pip"/>
            <geom name="ring_middle_visual" class="visual" size="0.0078" fromto="0 0 0 0.0314 0 0"/>
            <geom name="ring_middle_collision" class="collision" size="0.0078" fromto="0 0 0 0.0314 0 0"/>
            <body name="ring_distal" pos="0.0314 0 0" gravcomp="1">
              <joint name="ring_dip" class="finger_dip"/>
              <geom name="ring_distal_visual" class="visual" size="0.0068" fromto="0 0 0 0.0203 0 0"/>
              <geom name="ring_distal_collision" class="fingertip" size="0.0068" fromto="0 0 0 0.0203 0 0"/>
              <site name="ring_tip" pos="0.0203 0 0" size="0.002" rgba="1 0.2 0.2 1"/>
            </body>
          </body>
        </body>
      </body>
      <body name="little_base" pos="0.04 -0.029 0.0">
        <body name="little_proximal" gravcomp="1">
          <joint name="little_mcp" class="finger_mcp"/>
          <geom name="little_proximal_visual" class="visual" size="0.008" fromto="0 0 0 0.0391 0 0"/>
          <geom name="little_proximal_collision" class="collision" size="0.008" fromto="0 0 0 0.0391 0 0"/>
          <body name="little_middle" pos="0.0391 0 0" gravcomp="1">
            <joint name="little_pip" class="finger_pip"/>
            <geom name="little_middle_visual" class="visual" size="0.007" fromto="0 0 0 0.0222 0 0"/>
            <geom name="little_middle_collision" class="collision" size="0.007" fromto="0 0 0 0.0222 0 0"/>
            <body name="little_distal" pos="0.0222 0 0" gravcomp="1">
              <joint name="little_dip" class="finger_dip"/>
              <geom name="little_distal_visual" class="visual" size="0.0062" fromto="0 0 0 0.0177 0 0"/>
              <geom name="little_distal_collision" class="fingertip" size="0.0062" fromto="0 0 0 0.0177 0 0"/>
              <site name="little_tip" pos="0.0177 0 0" size="0.002" rgba="1 0.2 0.2 1"/>
            </body>
          </body>
        </body>
      </body>
      <body name="thumb_base" pos="-0.04 0.0 -0.006" xyaxes="-0.9397 0 -0.342 0 -1 0">
        <body name="thumb_proximal" gravcomp="1">
          <joint name="thumb_mcp" class="thumb_mcp"/>
          <geom name="thumb_proximal_visual" class="visual" size="0.01" fromto="0 0 0 0.0477 0 0"/>
          <geom name="thumb_proximal_collision" class="collision" size="0.01" fromto="0 0 0 0.0477 0 0"/>
          <body name="thumb_middle" pos="0.0477 0 0" gravcomp="1">
            <joint name="thumb_pip" class="thumb_pip"/>
            <geom name="thumb_middle_visual" class="visual" size="0.009" fromto="0 0 0 0.0372 0 0"/>
            <geom name="thumb_middle_collision" class="collision" size="0.009" fromto="0 0 0 0.0372 0 0"/>
            <body name="thumb_distal" pos="0.0372 0 0" gravcomp="1">
              <joint name="thumb_dip" class="thumb_dip"/>
              <geom name="thumb_distal_visual" class="visual" size="0.008" fromto="0 0 0 0.03 0 0"/>
              <geom name="thumb_distal_collision" class="fingertip" size="0.008" fromto="0 0 0 0.03 0 0"/>
              <site name="thumb_tip" pos="0.03 0 0" size="0.002" rgba="1 0.2 0.2 1"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <equality>
    <weld name="palm_weld" body1="palm" body2="hand_target" solref="0.01 1"/>
    <joint name="index_coupling" joint1="index_dip" joint2="index_pip" polycoef="0 0.62 0 0 0" solref="0.004 1"/>
    <joint name="middle_coupling" joint1="middle_dip" joint2="middle_pip" polycoef="0 0.62 0 0 0" solref="0.004 1"/>
    <joint name="ring_coupling" joint1="ring_dip" joint2="ring_pip" polycoef="0 0.62 0 0 0" solref="0.004 1"/>
    <joint name="little_coupling" joint1="little_dip" joint2="little_pip" polycoef="0 0.62 0 0 0" solref="0.004 1"/>
    <joint name="thumb_coupling" joint1="thumb_dip" joint2="thumb_pip" polycoef="0 0.8 0 0 0" solref="0.004 1"/>
  </equality>

  <actuator>
    <position name="index_mcp" joint="index_mcp" class="finger"/>
    <position name="index_pip" joint="index_pip" class="finger"/>
    <position name="middle_mcp" joint="middle_mcp" class="finger"/>
    <position name="middle_pip" joint="middle_pip" class="finger"/>
    <position name="ring_mcp" joint="ring_mcp" class="finger"/>
    <position name="ring_pip" joint="ring_pip" class="finger"/>
    <position name="little_mcp" joint="little_mcp" class="finger"/>
    <position name="little_pip" joint="little_pip" class="finger"/>
    <position name="thumb_mcp" joint="thumb_mcp" class="thumb"/>
    <position name="thumb_pip" joint="thumb_pip" class="thumb"/>
  </actuator>
</mujoco>
