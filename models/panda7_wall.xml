<!--
  panda7_wall.xml: models/panda7.xml (every arm number and its source as documented there) in a
  scene with a wall, for scenarios/panda7-wall.json. Changed from panda7.xml, and nothing else:
  - contacts enabled (<flag contact="enable"/>); the arm's own geoms keep contype = conaffinity
    = 0, so only the flange sphere below touches anything;
  - a contact sphere of radius 0.01 m at the flange site on link7 (contype = conaffinity = 1,
    massless: the arm's dynamics are panda7.xml's);
  - a fixed wall: a box with its face at x = 0.33 m (0.0131 m beyond the sphere's surface at the
    'ready' keyframe, where the flange is at x = 0.30689 m), normal -x, MuJoCo's default
    solref/solimp (0.02 s, damping ratio 1: a soft constraint, not a measured stiffness) and
    friction 1 (MuJoCo's default; no source: a wall of unspecified material).
  The contact sphere is on link7, not on a force-sensed tool body: the tip force-torque sensor
  does not see the wall, so the controller's measured force is the applied one only.
-->
<mujoco model="panda7_wall">
  <compiler angle="radian" autolimits="false"/>
  <size nstack="60000" njmax="40" nconmax="5"/>
  <option timestep="0.001" gravity="0 0 -9.81" integrator="RK4">
    <flag contact="enable"/>
  </option>

  <default>
    <joint type="hinge" axis="0 0 1" limited="true" damping="0" armature="0" frictionloss="0"/>
    <geom type="sphere" size="0.04" contype="0" conaffinity="0" rgba="0.9 0.9 0.9 1"/>
    <motor gear="1" ctrllimited="true"/>
  </default>

  <worldbody>
    <geom name="wall" type="box" pos="0.38 0 0.6" size="0.05 0.5 0.5" contype="1" conaffinity="1" rgba="0.6 0.6 0.8 1"/>
    <body name="link1" pos="0 0 0.333">
      <joint name="joint1" range="-2.8973 2.8973"/>
      <inertial pos="0.003875 0.002081 0" mass="4.970684"
                fullinertia="0.70337 0.70661 0.009117 -0.000139 0.006772 0.019169"/>
      <geom/>
      <body name="link2" pos="0 0 0" euler="-1.5707963267948966 0 0">
        <joint name="joint2" range="-1.7628 1.7628"/>
        <inertial pos="-0.003141 -0.02872 0.003495" mass="0.646926"
                  fullinertia="0.007962 0.02811 0.025995 -0.003925 0.010254 0.000704"/>
        <geom/>
        <body name="link3" pos="0 -0.316 0" euler="1.5707963267948966 0 0">
          <joint name="joint3" range="-2.8973 2.8973"/>
          <inertial pos="0.027518 0.039252 -0.066502" mass="3.228604"
                    fullinertia="0.037242 0.036155 0.01083 -0.004761 -0.011396 -0.012805"/>
          <geom/>
          <body name="link4" pos="0.0825 0 0" euler="1.5707963267948966 0 0">
            <joint name="joint4" range="-3.0718 -0.0698"/>
            <inertial pos="-0.05317 0.104419 0.027454" mass="3.587895"
                      fullinertia="0.025853 0.019552 0.028323 0.007796 -0.001332 0.008641"/>
            <geom/>
            <body name="link5" pos="-0.0825 0.384 0" euler="-1.5707963267948966 0 0">
              <joint name="joint5" range="-2.8973 2.8973"/>
              <inertial pos="-0.011953 0.041065 -0.038437" mass="1.225946"
                        fullinertia="0.035549 0.029474 0.008627 -0.002117 -0.004037 0.000229"/>
              <geom/>
              <body name="link6" pos="0 0 0" euler="1.5707963267948966 0 0">
                <joint name="joint6" range="-0.0175 3.7525"/>
                <inertial pos="0.060149 -0.014117 -0.010517" mass="1.666555"
                          fullinertia="0.001964 0.004354 0.005433 0.000109 -0.001158 0.000341"/>
                <geom/>
                <body name="link7" pos="0.088 0 0" euler="1.5707963267948966 0 0">
                  <joint name="joint7" range="-2.8973 2.8973"/>
                  <inertial pos="0.010517 -0.004252 0.061597" mass="0.735522"
                            fullinertia="0.012516 0.010027 0.004815 -0.000428 -0.001196 -0.000741"/>
                  <geom/>
                  <site name="flange" pos="0 0 0.107" size="0.02"/>
                  <geom name="flange_ball" pos="0 0 0.107" size="0.01" mass="0" contype="1" conaffinity="1"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="motor1" joint="joint1" ctrlrange="-87 87"/>
    <motor name="motor2" joint="joint2" ctrlrange="-87 87"/>
    <motor name="motor3" joint="joint3" ctrlrange="-87 87"/>
    <motor name="motor4" joint="joint4" ctrlrange="-87 87"/>
    <motor name="motor5" joint="joint5" ctrlrange="-12 12"/>
    <motor name="motor6" joint="joint6" ctrlrange="-12 12"/>
    <motor name="motor7" joint="joint7" ctrlrange="-12 12"/>
  </actuator>

  <keyframe>
    <key name="ready" qpos="0 -0.7853981633974483 0 -2.356194490192345 0 1.5707963267948966 0.7853981633974483"/>
  </keyframe>
</mujoco>
