<!-- A 4 m x 4 m walled room with a box in it, for contact-rule tests of the robot (suite.robot):
     straight walls for sliding at an angle and head-on, the room's corners for corners. House
     collision geoms use MuJoCo's default contype / conaffinity 1, like generated houses. -->
<mujoco model="walls">
  <worldbody>
    <geom name="floor" type="plane" size="3 3 0.1" pos="0 0 0"/>
    <geom name="wall_east" type="box" size="0.05 2.05 0.6" pos="2.05 0 0.6"/>
    <geom name="wall_west" type="box" size="0.05 2.05 0.6" pos="-2.05 0 0.6"/>
    <geom name="wall_north" type="box" size="2.05 0.05 0.6" pos="0 2.05 0.6"/>
    <geom name="wall_south" type="box" size="2.05 0.05 0.6" pos="0 -2.05 0.6"/>
    <geom name="block" type="box" size="0.3 0.2 0.4" pos="-0.9 0.8 0.4" euler="0 0 0.5"/>
  </worldbody>
</mujoco>
