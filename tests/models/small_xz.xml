<!--
  small_xz.xml: a small 3-link arm written as MuJoCo's planar examples are: x-z plane, hinges
  about +y (task coordinates e1 = x, e2 = y × x = -z, so gravity -z is +9.81 along e2), links
  along -z (hanging at q = 0), masses and inertias from geom density (1000 kg/m³, MuJoCo's
  default), <default> classes, motors with ctrlrange from a <default>. Link inertias are about
  1e-3 kg m²: verify's excitation must be sized from the model (tests/verify_scaling.rs).
-->
<mujoco model="small_xz">
  <compiler angle="radian" autolimits="false"/>
  <size nstack="20000" njmax="20" nconmax="5"/>
  <option timestep="0.001" gravity="0 0 -9.81" integrator="RK4">
    <flag contact="disable"/>
  </option>
  <default>
    <joint type="hinge" axis="0 1 0" damping="0.001"/>
    <geom type="capsule" size="0.02" contype="0" conaffinity="0"/>
    <motor gear="1" ctrllimited="true" ctrlrange="-0.5 0.5"/>
  </default>
  <worldbody>
    <body name="l1">
      <joint name="j1"/>
      <geom fromto="0 0 0 0 0 -0.3"/>
      <body name="l2" pos="0 0 -0.3">
        <joint name="j2"/>
        <geom fromto="0 0 0 0 0 -0.25"/>
        <body name="l3" pos="0 0 -0.25">
          <joint name="j3"/>
          <geom fromto="0 0 0 0 0 -0.2"/>
          <site name="tip" pos="0 0 -0.2"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="m1" joint="j1"/>
    <motor name="m2" joint="j2"/>
    <motor name="m3" joint="j3"/>
  </actuator>
</mujoco>
