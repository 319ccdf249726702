<!-- Robotiq 2F-140 as a parallel-jaw gripper, in Robotiq's base-link frame as GraspGen uses it:
     origin at the base's mounting face, +z approach, fingers slide along ±x. Published: stroke
     140 mm (each finger opens 0.07), grip force 10–125 N. From Robotiq's URDF
     (robotiq_arg2f_140_model): pads 30 mm wide, 70 mm long, 7.5 mm thick, on the same housing
     as the 2F-85. The real fingertips ride a four-bar linkage: the pad centre rises from z 0.1770
     (open) to 0.2007 (closed); here it stays at the middle, z 0.1888, within ±11.9 mm of the real
     path over the whole stroke (docs/grippers.md). Behind each pad a finger body joins it to the
     housing, outboard of the pad face. Joint values are each finger's opening (0 closed … 0.07
     open); `ref` makes the written geometry the open state. The scene sets the
     hand's pose, the fingers' damping and every colliding geom's contact from the protocol
     (engine/mujoco/scene.rs). -->
<mujoco model="robotiq 2f-140">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="hand"><geom contype="2" conaffinity="1" rgba="0.85 0.85 0.9 1"/></default>
    <default class="finger"><geom contype="2" conaffinity="1" rgba="0.25 0.25 0.3 1"/></default>
  </default>
  <worldbody>
    <body name="hand" gravcomp="1">
      <freejoint name="hand_free"/>
      <inertial pos="0 0 0.035" mass="1.0" diaginertia="0.0014 0.0014 0.0009"/>
      <geom name="housing" class="hand" type="box" pos="0 0 0.0305" size="0.0435 0.0325 0.0305"/>
      <site name="tcp" pos="0 0 0.1888" size="0.003"/>
      <body name="finger_left" gravcomp="1">
        <joint name="finger_left" type="slide" axis="1 0 0" ref="0.07" range="0 0.07"/>
        <inertial pos="0.078 0 0.15" mass="0.08" diaginertia="5e-5 5e-5 1e-5"/>
        <geom name="pad_left" class="finger" type="box" pos="0.07375 0 0.1888" size="0.00375 0.015 0.035"/>
        <geom name="body_left" class="finger" type="box" pos="0.0825 0 0.1424" size="0.005 0.015 0.0814"/>
      </body>
      <body name="finger_right" gravcomp="1">
        <joint name="finger_right" type="slide" axis="-1 0 0" ref="0.07" range="0 0.07"/>
        <inertial pos="-0.078 0 0.15" mass="0.08" diaginertia="5e-5 5e-5 1e-5"/>
        <geom name="pad_right" class="finger" type="box" pos="-0.07375 0 0.1888" size="0.00375 0.015 0.035"/>
        <geom name="body_right" class="finger" type="box" pos="-0.0825 0 0.1424" size="0.005 0.015 0.0814"/>
      </body>
    </body>
  </worldbody>
</mujoco>
