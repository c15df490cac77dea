<!--
  table1_xz_x.xml: the Table I arm of models/planar3.xml drawn as MuJoCo's own planar examples
  are: in the x-z plane, hinges about -y, gravity along -z, links along +x as in planar3 (q = 0 lays the arm
  along +x), joint and motor settings from <default> classes, the motors in an <include>d file.
  Task coordinates: hinges about -y give e1 = x, e2 = (-y) x x = z, so the paper scenario's
  x0 = [0.4, 2.0] is the world point (0.4, *, 2.0) and gravity is [0, -9.81] in the plane, as
  for planar3 (src/mjcf.rs, Plane). Izz of Table I becomes Iyy here (diaginertia 25 50 25).
  tests/planes.rs runs scenarios/paper.json (controller model: the Table I preset) on it
  against planar3. table1_xz.xml is the same arm with its links along +z.
-->
<mujoco model="table1_xz_x">
  <compiler angle="radian" autolimits="false"/>
  <size nstack="20000" njmax="20" nconmax="5"/>
  <option timestep="0.001" gravity="0 0 -9.81" integrator="RK4">
    <flag contact="disable"/>
  </option>
  <default>
    <default class="arm">
      <joint type="hinge" axis="0 -1 0" limited="false"/>
      <geom type="capsule" size="0.04" contype="0" conaffinity="0"/>
    </default>
    <default class="drive">
      <motor gear="1" ctrllimited="false"/>
    </default>
  </default>
  <worldbody>
    <body name="link1" childclass="arm">
      <joint name="joint1"/>
      <inertial pos="0.8 0 0" mass="10" diaginertia="25 50 25"/>
      <geom fromto="0 0 0 1.6 0 0"/>
      <body name="link2" pos="1.6 0 0">
        <joint name="joint2"/>
        <inertial pos="0.65 0 0" mass="8" diaginertia="25 50 25"/>
        <geom fromto="0 0 0 1.3 0 0"/>
        <body name="link3" pos="1.3 0 0">
          <joint name="joint3"/>
          <inertial pos="0.35 0 0" mass="2" diaginertia="25 50 25"/>
          <geom fromto="0 0 0 0.7 0 0"/>
          <site name="tip" pos="0.7 0 0" size="0.05"/>
        </body>
      </body>
    </body>
  </worldbody>
  <include file="table1_xz_motors.xml"/>
</mujoco>
