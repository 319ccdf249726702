<!-- Franka hand from primitives, in ACRONYM's "panda" gripper frame: origin at the flange,
     +z approach, fingers slide along ±x. Dimensions from ACRONYM's collision mesh and
     franka_description (see docs/protocol.md). Each finger touches with its pad only
     (inner face at x = ±q for z 0.0946…0.1122, y ±0.0087); below it the finger slopes
     back to x = ±(q + 0.0151) at z 0.0768, as in the collision mesh. The pad's top inner edge is
     rounded (radius 5 mm, a capsule along y), as the rubber fingertip is: with a sharp edge, bulky
     objects pinched at the very fingertip stayed in the hand where FleX dropped them
     (docs/protocol.md). The scene sets the hand's pose, the fingers' damping
     and every colliding geom's contact from the protocol (engine/mujoco/scene.rs).
     Joint values are the opening of each finger (0 closed … 0.04 open); `ref` makes the
     written geometry the open state. -->
<mujoco model="franka hand">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="hand"><geom contype="2" conaffinity="1" rgba="0.85 0.85 0.9 1"/></default>
    <default class="finger"><geom contype="2" conaffinity="1" rgba="0.25 0.25 0.3 1"/></default>
  </default>
  <worldbody>
    <body name="hand" gravcomp="1">
      <freejoint name="hand_free"/>
      <inertial pos="0 0 0.03" mass="0.73" diaginertia="0.0025 0.0022 0.0012"/>
      <geom name="palm" class="hand" type="box" pos="0 0 0.0163" size="0.1004 0.0316 0.0422"/>
      <geom name="palm_bar" class="hand" type="box" pos="0 0 0.0622" size="0.1 0.0175 0.0038"/>
      <site name="tcp" pos="0 0 0.1034" size="0.003"/>
      <body name="finger_left" gravcomp="1">
        <joint name="finger_left" type="slide" axis="1 0 0" ref="0.04" range="0 0.04"/>
        <inertial pos="0.052 0 0.095" mass="0.015" diaginertia="2.3e-6 2.3e-6 1.0e-6"/>
        <geom name="pad_left" class="finger" type="box" pos="0.04715 0 0.1009" size="0.00715 0.0087 0.0063"/>
        <geom name="tip_left" class="finger" type="capsule" fromto="0.045 -0.0037 0.1072 0.045 0.0037 0.1072" size="0.005"/>
        <geom name="tip_back_left" class="finger" type="box" pos="0.04965 0 0.1097" size="0.00465 0.0087 0.0025"/>
        <geom name="slope_left" class="finger" type="box" pos="0.0514 0 0.0889" euler="0 -0.7034 0" size="0.005 0.0087 0.01167"/>
        <geom name="body_left" class="finger" type="box" pos="0.06015 0 0.0857" size="0.00505 0.0105 0.0089"/>
      </body>
      <body name="finger_right" gravcomp="1">
        <joint name="finger_right" type="slide" axis="-1 0 0" ref="0.04" range="0 0.04"/>
        <inertial pos="-0.052 0 0.095" mass="0.015" diaginertia="2.3e-6 2.3e-6 1.0e-6"/>
        <geom name="pad_right" class="finger" type="box" pos="-0.04715 0 0.1009" size="0.00715 0.0087 0.0063"/>
        <geom name="tip_right" class="finger" type="capsule" fromto="-0.045 -0.0037 0.1072 -0.045 0.0037 0.1072" size="0.005"/>
        <geom name="tip_back_right" class="finger" type="box" pos="-0.04965 0 0.1097" size="0.00465 0.0087 0.0025"/>
        <geom name="slope_right" class="finger" type="box" pos="-0.0514 0 0.0889" euler="0 0.7034 0" size="0.005 0.0087 0.01167"/>
        <geom name="body_right" class="finger" type="box" pos="-0.06015 0 0.0857" size="0.00505 0.0105 0.0089"/>
      </body>
    </body>
  </worldbody>
</mujoco>
