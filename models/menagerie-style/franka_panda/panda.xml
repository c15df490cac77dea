<!--
  panda.xml: a Franka Emika Panda with its hand, written for cosim in the layout of the MuJoCo
  Menagerie's robot files (github.com/google-deepmind/mujoco_menagerie, franka_emika_panda):
  default classes under one "panda" class set by childclass, "visual" and "collision" geoms
  that are meshes from meshdir="assets", body frames given as quaternions, <inertial> with
  fullinertia, two finger slides coupled by a tendon and an equality, position servos
  (<general biastype="affine">) on every joint, a "home" keyframe, and the arm included by
  scene.xml beside a floor and a light. It is the test case for reading such a file: the numbers
  are NOT Menagerie's and the meshes do not exist (assets/ is absent on purpose). Strip them
  first, as docs/spatial.md shows:
      python3 scripts/strip-meshes.py models/menagerie-style/franka_panda out/panda-nomesh

  Sources of every number:
  - Kinematics (body pos and quat), joint ranges, the 87/12 N m torque limits (forcerange), the
    masses, centres of mass and inertias of links 1-7: as in models/panda7.xml, which names
    their sources (Franka's FCI DH table and limits; Gaz et al., IEEE RA-L 2019). Each body
    frame is the modified-DH frame: quat "1 -1 0 0" is Rx(-pi/2), "1 1 0 0" is Rx(+pi/2)
    (MuJoCo normalises them).
  - link0 (the base, fixed to the world) carries a chosen 0.63 kg so that the file has a
    massive base body as Menagerie's do; it does not move and does not enter the dynamics.
  - Hand: a lump of 0.73 kg (the order of Franka's hand, about 0.7 kg) at 3 cm along the flange
    axis, fingers 0.015 kg each on slides 0-4 cm; armature 0.1 and damping 1 on the arm's joints;
    the servo gains (kp 4500 N m/rad, kv 450 N m s/rad on joints 1-4; 2000 and 200 on 5-7):
    chosen, of the size Menagerie's files carry, not identified. cosim reads armature and damping
    from the file (controller_model "from-mjcf") and drives the joints with torques, so the
    servos are disabled in memory (the scenario's "plant": {"actuators": "ideal"}).
  - "attachment_site": the flange centre, d = 0.107 m along link 7's z (FCI DH table).
-->
<mujoco model="panda">
  <compiler angle="radian" meshdir="assets" autolimits="true"/>

  <option integrator="implicit"/>

  <default>
    <default class="panda">
      <material specular="0.5" shininess="0.25"/>
      <joint armature="0.1" damping="1" axis="0 0 1" range="-2.8973 2.8973"/>
      <general dyntype="none" biastype="affine" ctrlrange="-2.8973 2.8973" forcerange="-87 87"/>
      <default class="finger">
        <joint axis="0 1 0" type="slide" range="0 0.04"/>
      </default>
      <default class="visual">
        <geom type="mesh" contype="0" conaffinity="0" group="2"/>
      </default>
      <default class="collision">
        <geom type="mesh" group="3"/>
        <default class="fingertip_pad">
          <geom type="box" size="0.0085 0.004 0.0085" pos="0 0.0055 0.0445"/>
        </default>
      </default>
    </default>
  </default>

  <asset>
    <material class="panda" name="white" rgba="1 1 1 1"/>
    <material class="panda" name="off_white" rgba="0.901961 0.921569 0.929412 1"/>
    <material class="panda" name="black" rgba="0.25 0.25 0.25 1"/>

    <mesh name="link0_c" file="link0.stl"/>
    <mesh name="link1_c" file="link1.stl"/>
    <mesh name="link2_c" file="link2.stl"/>
    <mesh name="link3_c" file="link3.stl"/>
    <mesh name="link4_c" file="link4.stl"/>
    <mesh name="link5_c" file="link5.stl"/>
    <mesh name="link6_c" file="link6.stl"/>
    <mesh name="link7_c" file="link7.stl"/>
    <mesh name="hand_c" file="hand.stl"/>

    <mesh file="link0.obj"/>
    <mesh file="link1.obj"/>
    <mesh file="link2.obj"/>
    <mesh file="link3.obj"/>
    <mesh file="link4.obj"/>
    <mesh file="link5.obj"/>
    <mesh file="link6.obj"/>
    <mesh file="link7.obj"/>
    <mesh file="hand.obj"/>
    <mesh file="finger.obj"/>
  </asset>

  <worldbody>
    <body name="link0" childclass="panda">
      <inertial mass="0.63" pos="-0.04 0 0.05" diaginertia="0.0032 0.0039 0.0043"/>
      <geom mesh="link0" material="off_white" class="visual"/>
      <geom mesh="link0_c" class="collision"/>
      <body name="link1" pos="0 0 0.333">
        <inertial mass="4.970684" pos="0.003875 0.002081 0"
          fullinertia="0.70337 0.70661 0.009117 -0.000139 0.006772 0.019169"/>
        <joint name="joint1"/>
        <geom mesh="link1" material="white" class="visual"/>
        <geom mesh="link1_c" class="collision"/>
        <body name="link2" quat="1 -1 0 0">
          <inertial mass="0.646926" pos="-0.003141 -0.02872 0.003495"
            fullinertia="0.007962 0.02811 0.025995 -0.003925 0.010254 0.000704"/>
          <joint name="joint2" range="-1.7628 1.7628"/>
          <geom mesh="link2" material="white" class="visual"/>
          <geom mesh="link2_c" class="collision"/>
          <body name="link3" pos="0 -0.316 0" quat="1 1 0 0">
            <inertial mass="3.228604" pos="0.027518 0.039252 -0.066502"
              fullinertia="0.037242 0.036155 0.01083 -0.004761 -0.011396 -0.012805"/>
            <joint name="joint3"/>
            <geom mesh="link3" material="white" class="visual"/>
            <geom mesh="link3_c" class="collision"/>
            <body name="link4" pos="0.0825 0 0" quat="1 1 0 0">
              <inertial mass="3.587895" pos="-0.05317 0.104419 0.027454"
                fullinertia="0.025853 0.019552 0.028323 0.007796 -0.001332 0.008641"/>
              <joint name="joint4" range="-3.0718 -0.0698"/>
              <geom mesh="link4" material="white" class="visual"/>
              <geom mesh="link4_c" class="collision"/>
              <body name="link5" pos="-0.0825 0.384 0" quat="1 -1 0 0">
                <inertial mass="1.225946" pos="-0.011953 0.041065 -0.038437"
                  fullinertia="0.035549 0.029474 0.008627 -0.002117 -0.004037 0.000229"/>
                <joint name="joint5"/>
                <geom mesh="link5" material="black" class="visual"/>
                <geom mesh="link5_c" class="collision"/>
                <body name="link6" quat="1 1 0 0">
                  <inertial mass="1.666555" pos="0.060149 -0.014117 -0.010517"
                    fullinertia="0.001964 0.004354 0.005433 0.000109 -0.001158 0.000341"/>
                  <joint name="joint6" range="-0.0175 3.7525"/>
                  <geom mesh="link6" material="off_white" class="visual"/>
                  <geom mesh="link6_c" class="collision"/>
                  <body name="link7" pos="0.088 0 0" quat="1 1 0 0">
                    <inertial mass="0.735522" pos="0.010517 -0.004252 0.061597"
                      fullinertia="0.012516 0.010027 0.004815 -0.000428 -0.001196 -0.000741"/>
                    <joint name="joint7"/>
                    <geom mesh="link7" material="black" class="visual"/>
                    <geom mesh="link7_c" class="collision"/>
                    <body name="hand" pos="0 0 0.107" quat="0.9238795 0 0 -0.3826834">
                      <inertial mass="0.73" pos="0 0 0.03" diaginertia="0.001 0.0025 0.0017"/>
                      <site name="attachment_site"/>
                      <geom mesh="hand" material="off_white" class="visual"/>
                      <geom mesh="hand_c" class="collision"/>
                      <body name="left_finger" pos="0 0 0.0584">
                        <inertial mass="0.015" pos="0 0 0" diaginertia="2.375e-06 2.375e-06 7.5e-07"/>
                        <joint name="finger_joint1" class="finger"/>
                        <geom mesh="finger" material="off_white" class="visual"/>
                        <geom class="fingertip_pad"/>
                      </body>
                      <body name="right_finger" pos="0 0 0.0584" quat="0 0 0 1">
                        <inertial mass="0.015" pos="0 0 0" diaginertia="2.375e-06 2.375e-06 7.5e-07"/>
                        <joint name="finger_joint2" class="finger"/>
                        <geom mesh="finger" material="off_white" class="visual"/>
                        <geom class="fingertip_pad"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <fixed name="split">
      <joint joint="finger_joint1" coef="0.5"/>
      <joint joint="finger_joint2" coef="0.5"/>
    </fixed>
  </tendon>

  <equality>
    <joint joint1="finger_joint1" joint2="finger_joint2" solimp="0.95 0.99 0.001" solref="0.005 1"/>
  </equality>

  <actuator>
    <general class="panda" name="actuator1" joint="joint1" gainprm="4500" biasprm="0 -4500 -450"/>
    <general class="panda" name="actuator2" joint="joint2" gainprm="4500" biasprm="0 -4500 -450"
      ctrlrange="-1.7628 1.7628"/>
    <general class="panda" name="actuator3" joint="joint3" gainprm="3500" biasprm="0 -3500 -350"/>
    <general class="panda" name="actuator4" joint="joint4" gainprm="3500" biasprm="0 -3500 -350"
      ctrlrange="-3.0718 -0.0698"/>
    <general class="panda" name="actuator5" joint="joint5" gainprm="2000" biasprm="0 -2000 -200"
      forcerange="-12 12"/>
    <general class="panda" name="actuator6" joint="joint6" gainprm="2000" biasprm="0 -2000 -200"
      forcerange="-12 12" ctrlrange="-0.0175 3.7525"/>
    <general class="panda" name="actuator7" joint="joint7" gainprm="2000" biasprm="0 -2000 -200"
      forcerange="-12 12"/>
    <general class="panda" name="actuator8" tendon="split" forcerange="0 255" ctrlrange="0 255"
      gainprm="0.01568627451 0 0" biasprm="0 -100 -10"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 -0.785398 0 -2.356194 0 1.570796 0.785398 0.04 0.04"
      ctrl="0 -0.785398 0 -2.356194 0 1.570796 0.785398 255"/>
  </keyframe>
</mujoco>
