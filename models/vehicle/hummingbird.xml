<!--
  mjflap free-flight vehicle "hummingbird": a Purdue-hummingbird-like vehicle (12.45 g, 70 mm wing, 21.2 mm mean chord, 34 Hz)
  A free body carrying two rigid wings, each on a flap hinge and a rotation hinge driven by
  position servos (servo actuation). Constants and their sources: README.md.

  Frames (docs/conventions.md, z up): the body frame has x forward, y to the left, z up, its
  origin at the body's centre of mass. Each wing hangs from a stroke-plane frame fixed to the
  body at its wing base B: left_stroke_plane is the body frame moved to B; right_stroke_plane is
  also turned by pi about z, so its y axis points along the right wing's span. Inside each stroke
  plane the hinges are the flapper's (models/flapper): flap about z_s, rotation about y_1, the
  wing frame F_w with x_w the normal, y_w the span, the chord towards -z_w. A mirror-symmetric
  beat commands the right wing the negated angles of the left (mjflap.vehicle.model).
  The wings' membrane geoms are added at load time from the planform, the one the blade elements
  use; the timestep is replaced at load time by T / steps_per_beat.
  SI units; angles in radians.
-->
<mujoco model="hummingbird">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>

  <!-- density and viscosity stay 0: mjflap's aero models act through xfrc_applied. implicitfast
       integrates the servos' kv implicitly. -->
  <option timestep="7.35e-05" integrator="implicitfast" gravity="0 0 -9.81" density="0" viscosity="0"/>

  <default>
    <default class="vehicle">
      <joint type="hinge" armature="0" damping="0" limited="false"/>
      <geom contype="0" conaffinity="0" group="1" density="0"/>
      <default class="wing_membrane">
        <geom type="box" rgba="0.75 0.85 0.95 0.6"/>
      </default>
      <default class="servo">
        <position ctrlrange="-10 10" forcerange="-1000 1000"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="body" pos="0 0 1" childclass="vehicle">
      <freejoint name="root"/>
      <!-- The fuselage: a uniform solid ellipsoid (README). -->
      <inertial pos="0 0 0" mass="0.012048" diaginertia="1.746960e-06 1.746960e-06 4.819200e-07"/>
      <geom name="fuselage" type="ellipsoid" size="0.01 0.01 0.025" rgba="0.3 0.3 0.35 1"/>
      <site name="imu" size="0.002" group="2"/>
      <body name="left_stroke_plane" pos="0 0.005 0.015">
        <body name="left_flap">
          <joint name="left_flap" axis="0 0 1"/>
          <inertial pos="0 0 0" mass="1e-6" diaginertia="1e-12 1e-12 1e-12"/>
          <body name="left_wing">
            <joint name="left_rotation" axis="0 1 0"/>
            <!-- A uniform lamina of the scaled planform, 0.2 g: geometry.mass.lamina_mass_properties, 7 digits (README). -->
            <inertial pos="0 0.03216067 -0.01122078" mass="0.0002" fullinertia="7.531882e-08 9.363878e-09 6.595497e-08 0 0 -3.031123e-09"/>
          </body>
        </body>
      </body>
      <body name="right_stroke_plane" pos="0 -0.005 0.015" quat="0 0 0 1">
        <body name="right_flap">
          <joint name="right_flap" axis="0 0 1"/>
          <inertial pos="0 0 0" mass="1e-6" diaginertia="1e-12 1e-12 1e-12"/>
          <body name="right_wing">
            <joint name="right_rotation" axis="0 1 0"/>
            <inertial pos="0 0.03216067 -0.01122078" mass="0.0002" fullinertia="7.531882e-08 9.363878e-09 6.595497e-08 0 0 -3.031123e-09"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- kp N m/rad, kv N m s/rad: natural frequency 15 x 2 pi f on each hinge's inertia, damping
         ratio 1 (README). -->
    <position name="left_flap" class="servo" joint="left_flap" kp="2.8" kv="0.00175"/>
    <position name="left_rotation" class="servo" joint="left_rotation" kp="0.355" kv="0.00022"/>
    <position name="right_flap" class="servo" joint="right_flap" kp="2.8" kv="0.00175"/>
    <position name="right_rotation" class="servo" joint="right_rotation" kp="0.355" kv="0.00022"/>
  </actuator>

  <sensor>
    <!-- An IMU at the body's centre of mass. -->
    <gyro name="gyro" site="imu"/>
    <accelerometer name="accelerometer" site="imu"/>
  </sensor>

  <keyframe>
    <!-- Rest (MuJoCo Menagerie habit): level, 1 m up, wings at 0, servos holding 0. -->
    <key name="rest" qpos="0 0 1 1 0 0 0 0 0 0 0" ctrl="0 0 0 0"/>
  </keyframe>
</mujoco>
