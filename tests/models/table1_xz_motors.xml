<mujoco>
  <actuator>
    <motor name="motor1" joint="joint1" class="drive"/>
    <motor name="motor2" joint="joint2" class="drive"/>
    <motor name="motor3" joint="joint3" class="drive"/>
  </actuator>
</mujoco>
