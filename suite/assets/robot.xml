<!--
Differential-drive VLN robot, attached to a house by suite.robot.build_model (prefix "robot/").

Frame: the base body's origin is on the floor (z = 0 when the wheels touch a floor at z = 0),
between the two wheels; +x is forward, +y left. Everything fits inside a 0.1 m radius.

* All robot geoms are in group 4 (never rendered by the benchmark renderer, which draws groups
  0-2) so the camera cannot see the robot itself; the camera is also in front of the mast.
* Collision filter: robot geoms have contype 2 / conaffinity 1, house collision geoms 1 / 1, so
  the robot collides with the house (2 & 1 | 1 & 1) but never with itself (2 & 1 = 0).
* Wheels are spheres (a unique contact point, independent of GJK's choice along a cylinder's
  line contact). Casters are frictionless spheres with condim 1 and priority 1 (otherwise the
  floor's condim 3 wins and the casters brake the base), raised 1 mm so the wheels carry the
  load (with wheels and casters at one height the wheels carried almost no load; docs/design.md,
  "Reference points").
* Masses sit low (a heavy chassis, a light mast) so the accelerations the controller uses stay
  far below the tipping limit. Numeric controller settings (gains, force limits, timestep) live
  in suite/conf/robot/default.yaml and are applied by build_model.
-->
<mujoco model="vln_diffdrive">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="robot">
      <geom group="4" contype="2" conaffinity="1" condim="3" rgba="0.2 0.2 0.25 1"/>
      <default class="wheel">
        <geom type="sphere" size="0.03" mass="0.15" friction="1.0 0.005 0.0001" rgba="0.05 0.05 0.05 1"/>
        <joint type="hinge" axis="0 1 0" damping="0" armature="0.00005"/>
      </default>
      <default class="caster">
        <geom type="sphere" size="0.012" mass="0.01" condim="1" priority="1" friction="0 0 0"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="base" pos="0 0 0">
      <freejoint name="root"/>
      <!-- chassis: the 0.1 m collision radius; its bottom is 2.5 cm above the floor -->
      <geom name="chassis" class="robot" type="cylinder" size="0.1 0.04" pos="0 0 0.065" mass="0.5"/>
      <!-- ballast (mass only): keeps the centre of mass ~4.5 cm high, so braking / accelerating at
           5 m/s^2 leaves most of the weight on the driven wheels (traction) -->
      <geom name="ballast" class="robot" type="cylinder" size="0.08 0.005" pos="0 0 0.031" mass="3.5"
            contype="0" conaffinity="0"/>
      <!-- thin mast up to just below the camera -->
      <geom name="mast" class="robot" type="capsule" fromto="-0.02 0 0.11 -0.02 0 1.21" size="0.012" mass="0.05"/>
      <geom name="caster_front" class="caster" pos="0.085 0 0.013"/>
      <geom name="caster_back" class="caster" pos="-0.085 0 0.013"/>
      <body name="wheel_left" pos="0 0.068 0.03">
        <joint name="wheel_left" class="wheel"/>
        <geom name="wheel_left" class="wheel"/>
      </body>
      <body name="wheel_right" pos="0 -0.068 0.03">
        <joint name="wheel_right" class="wheel"/>
        <geom name="wheel_right" class="wheel"/>
      </body>
      <!-- RGB-D camera: looks along +x, image-up is +z; pos z / fovy are set from the config -->
      <camera name="eye" pos="0.03 0 1.25" xyaxes="0 -1 0 0 0 1" fovy="90"/>
      <site name="eye_site" pos="0.03 0 1.25" size="0.005" group="4"/>
    </body>
  </worldbody>
  <actuator>
    <!-- wheel velocity servos; kv and forcerange are overwritten from the config -->
    <velocity name="wheel_left" joint="wheel_left" kv="1" forcerange="-1 1"/>
    <velocity name="wheel_right" joint="wheel_right" kv="1" forcerange="-1 1"/>
  </actuator>
  <sensor>
    <!-- contacts of the chassis / mast with anything (the house): count and deepest distance,
         computed inside mj_step so the controller does not scan data.contact in Python -->
    <contact name="hit_chassis" geom1="chassis" data="found dist" reduce="mindist" num="1"/>
    <contact name="hit_mast" geom1="mast" data="found dist" reduce="mindist" num="1"/>
  </sensor>
</mujoco>
