<!-- Robotiq 2F-85 as a parallel-jaw gripper, in Robotiq's base-link frame as GraspGen uses it:
     origin at the base's mounting face, +z approach, fingers slide along ±x. Published: stroke
     85 mm (each finger opens 0.0425), grip force 20–235 N. From Robotiq's URDF
     (robotiq_arg2f_85_model): pads 22 mm wide, 37.5 mm long, 6.35 mm thick; the knuckle pivots at
     z 0.0549, so the housing box reaches z 0.061. The real fingertips ride a four-bar linkage: the
     pad centre rises from z 0.1303 (open) to 0.1444 (closed) as it closes; here it stays at the
     middle, z 0.1374, within ±7.1 mm of the real path over the whole stroke (docs/grippers.md).
     Behind each pad a finger body joins it to the housing, outboard of the pad face.
     Joint values are each finger's opening (0 closed … 0.0425 open); `ref` makes the written
     geometry the open state. The scene sets the hand's pose, the fingers' damping
     and every colliding geom's contact from the protocol (engine/mujoco/scene.rs). -->
<mujoco model="robotiq 2f-85">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="hand"><geom contype="2" conaffinity="1" rgba="0.85 0.85 0.9 1"/></default>
    <default class="finger"><geom contype="2" conaffinity="1" rgba="0.25 0.25 0.3 1"/></default>
  </default>
  <worldbody>
    <body name="hand" gravcomp="1">
      <freejoint name="hand_free"/>
      <inertial pos="0 0 0.035" mass="0.9" diaginertia="0.0012 0.0012 0.0008"/>
      <geom name="housing" class="hand" type="box" pos="0 0 0.0305" size="0.0435 0.0325 0.0305"/>
      <site name="tcp" pos="0 0 0.1374" size="0.003"/>
      <body name="finger_left" gravcomp="1">
        <joint name="finger_left" type="slide" axis="1 0 0" ref="0.0425" range="0 0.0425"/>
        <inertial pos="0.05 0 0.12" mass="0.05" diaginertia="2e-5 2e-5 5e-6"/>
        <geom name="pad_left" class="finger" type="box" pos="0.045675 0 0.1374" size="0.003175 0.011 0.01875"/>
        <geom name="body_left" class="finger" type="box" pos="0.05385 0 0.108575" size="0.005 0.011 0.047575"/>
      </body>
      <body name="finger_right" gravcomp="1">
        <joint name="finger_right" type="slide" axis="-1 0 0" ref="0.0425" range="0 0.0425"/>
        <inertial pos="-0.05 0 0.12" mass="0.05" diaginertia="2e-5 2e-5 5e-6"/>
        <geom name="pad_right" class="finger" type="box" pos="-0.045675 0 0.1374" size="0.003175 0.011 0.01875"/>
        <geom name="body_right" class="finger" type="box" pos="-0.05385 0 0.108575" size="0.005 0.011 0.047575"/>
      </body>
    </body>
  </worldbody>
</mujoco>
