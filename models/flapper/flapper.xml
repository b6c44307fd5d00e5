<!--
  mjflap robotic flapper (Sec. III.A, Fig. 5 of "Optimal Hovering Kinematics of Flapping Wings
  for Micro Air Vehicles"): a scaled rigid wing on two servo hinges with a six-axis force/torque
  sensor at its base.

  Frames follow docs/conventions.md (z up):
    stroke_plane  F_s: rotated about y_o by beta. beta is set when the model is loaded
                  (mjflap.lab.rig edits this body's quat through MjSpec); it is 0 here.
    flap          F_1: hinge "flap" about z_s (theta_f, Eq. 1).
    wing          F_w: hinge "rotation" about y_1 (theta_r), i.e. the leading edge. x_w is the
                  wing normal, y_w the span, the chord runs towards -z_w. The body origin is the
                  wing base B, where both hinge axes meet.
  The wing's planform geoms are added at load time from wing.csv, the same table the blade
  elements use, so geometry and aerodynamics cannot drift apart.

  SI units throughout; angles in radians.
-->
<mujoco model="flapper">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>

  <!-- density and viscosity stay 0: the blade-element model supplies the aerodynamics through
       xfrc_applied, and MuJoCo's own fluid forces would count the air twice. Euler keeps the
       accelerations seen by the force/torque sensor consistent with the integrated motion
       (actuator kv is integrated explicitly; there is no joint damping). The timestep is
       replaced at load time by T / (4 round(T / 2e-4 s)): 4 physics steps per ~5 kHz DAQ sample,
       a whole number of both per beat. -->
  <option timestep="2e-4" integrator="Euler" gravity="0 0 -9.81" density="0" viscosity="0"/>

  <default>
    <default class="flapper">
      <joint type="hinge" armature="0" damping="0" limited="false"/>
      <geom contype="0" conaffinity="0" group="1" density="0"/>
      <default class="visual_frame">
        <geom type="capsule" rgba="0.15 0.15 0.15 1"/>
      </default>
      <default class="wing_membrane">
        <!-- Added per planform segment by mjflap.lab.rig: Mylar film, 1 mm thick for display. -->
        <geom type="box" rgba="0.75 0.85 0.95 0.6"/>
      </default>
      <default class="servo">
        <!-- Position servos: force = kp (ctrl - q) - kv dq. mjflap.lab.rig shapes ctrl with velocity
             and computed-torque feedforward, so the loop acts as PD + feedforward:
             tau = kp e + kv de + tau_ff. Gains give natural frequencies of about 420 rad/s
             (flap) and 490 rad/s (rotation), far above the 20 f = 75 rad/s of the rotation
             reference filter, and Euler-stable even at a 2e-4 s step (omega_n dt < 0.1; the rig
             steps at ~5e-5 s). -->
        <position ctrlrange="-10 10" forcerange="-1000 1000"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="mount" pos="0 0 0.6" childclass="flapper">
      <!-- Rigid stand of the rig (massless for the simulation: it is welded to the world). -->
      <geom class="visual_frame" fromto="0 0 -0.6 0 0 -0.06" size="0.012"/>
      <body name="stroke_plane" quat="1 0 0 0">
        <site name="stroke_plane" size="0.005" group="2"/>
        <body name="flap">
          <joint name="flap" axis="0 0 1"/>
          <!-- Flap arm carrying the rotation servo and the sensor (estimate: 40 g at the axis). -->
          <inertial pos="0 0 0" mass="0.04" diaginertia="2e-5 2e-5 2e-5"/>
          <geom class="visual_frame" fromto="0 0 -0.05 0 0 0" size="0.01"/>
          <geom class="visual_frame" fromto="0 -0.045 0 0 -0.015 0" size="0.008"/>
          <body name="wing">
            <joint name="rotation" axis="0 1 0"/>
            <!-- Carbon-tube frame + Mylar membrane, 12 g (a project choice in the 10-20 g of a wing of this size), modelled as a
                 uniform lamina of wing.csv: mjflap.geometry.mass.lamina_mass_properties(planform,
                 0.012) to 7 digits, checked against this element by tests/test_models.py. A
                 planform with wing.csv's numbers flies this element; any other planform flies its
                 own lamina, computed by mjflap at load time. -->
            <inertial pos="0 0.11485954 -0.03200834" mass="0.012"
                      fullinertia="5.504754e-05 4.571800e-06 5.047574e-05 0 0 -1.852838e-06"/>
            <!-- Leading-edge spar, the rotation axis. -->
            <geom class="visual_frame" fromto="0 -0.012 0 0 0.25 0" size="0.002"/>
            <!-- Nano17 six-axis sensor between the rotation servo and the wing root, rotating with
                 the wing. Sensor z along the span, x along the wing normal (x_s = x_w,
                 y_s = -z_w, z_s = y_w). -->
            <site name="ft_sensor" pos="0 -0.012 0" quat="0.70710678 -0.70710678 0 0"
                  type="cylinder" size="0.0085 0.00725" rgba="0.8 0.6 0.2 1" group="1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- kp N m/rad, kv N m s/rad. Flap: J ~ 2.3e-4 kg m^2 about z_s (mj_fullM at theta_r = 0)
         -> omega_n ~ 420 rad/s, damping ratio ~ 1.25. Rotation: J_y(B) ~ 1.7e-5 kg m^2
         -> omega_n ~ 490 rad/s, damping ratio ~ 1. -->
    <position name="flap" class="servo" joint="flap" kp="40" kv="0.24"/>
    <position name="rotation" class="servo" joint="rotation" kp="4" kv="0.016"/>
  </actuator>

  <sensor>
    <!-- MuJoCo reports the wrench the parent (flap arm) applies to the wing subtree, in the site
         frame, moment about the site: inertia and gravity included. Loads applied through
         xfrc_applied (the aerodynamics) are external and therefore appear in it. -->
    <force name="ft_force" site="ft_sensor"/>
    <torque name="ft_torque" site="ft_sensor"/>
    <!-- Optical encoders: the exact joint angles; mjflap.lab.sensor quantises them. -->
    <jointpos name="encoder_flap" joint="flap"/>
    <jointpos name="encoder_rotation" joint="rotation"/>
  </sensor>

  <keyframe>
    <!-- Rest (MuJoCo Menagerie habit): wing level, both hinges at 0, servos holding 0. -->
    <key name="rest" qpos="0 0" ctrl="0 0"/>
  </keyframe>
</mujoco>
