<!--
  bipedplan's 12-DoF biped: the model the humanoid simulation walks on the planner's
  references. Written for this package (Apache-2.0, see LICENSE).

  Sizes follow the planner's defaults (bipedplan_ros.online.params.PlannerParams and
  bipedplan_ros.core.constants): total mass 60 kg (total_mass), each leg 6 kg
  (swing_leg_mass: everything below the pelvis), sole 0.2 m x 0.1 m (FOOT_LENGTH x
  FOOT_WIDTH) centred under the ankle, hips 0.2 m apart (nominal_step_width), and a
  whole-body CoM 0.80 m above the soles (com_height) in the "stand" keyframe, where the
  knees are bent by 1.2 rad (hip pitch -0.6, knee 1.2, ankle pitch -0.6 keeps the sole flat
  and the pelvis upright). The bent knees leave about 0.38 m of horizontal reach per leg at
  constant CoM height: the planner's longest step (max_step_length 0.4 m) plus what a push
  carries the CoM past the stance foot (with 0.25 m of reach a 0.3 m/s push while walking
  stretched the stance leg straight and lifted it).

  Frames: x forward, y left, z up (REP 103). A negative hip pitch swings the thigh forward,
  a positive knee angle folds the shank back.

  The torso carries pelvis, trunk, head and arms as one rigid body of 48 kg (the arms are
  fixed mass). Each leg: hip yaw (0.6 kg), hip roll (0.8 kg), thigh (2.4 kg, 0.34 m),
  shank (1.4 kg, 0.34 m), ankle pitch link (0.2 kg), foot (0.6 kg) with the ankle roll.
-->
<mujoco model="bipedplan_biped">
  <compiler angle="radian" autolimits="true"/>

  <!-- 1 ms step: the contact time constant below (10 ms) must span at least two steps
       to be stable, and the planner's control period (2 ms) is two steps. implicitfast
       integrates the actuators' velocity gains (kv) and the joint damping implicitly, so
       the stiff position servos do not need a smaller step. Pyramidal friction cones
       (the default) and 50 solver iterations settle the four sole-corner contacts of a
       flat foot every step. -->
  <option timestep="0.001" integrator="implicitfast" iterations="50" ls_iterations="20">
    <flag eulerdamp="disable"/>
  </option>

  <size memory="4M"/>

  <visual>
    <global offwidth="960" offheight="540"/>
  </visual>

  <default>
    <!-- Joints: the reflected rotor inertia (armature) and viscous friction of
         harmonic-drive actuators of a robot of this size (rotor inertia ~1e-5 kg m^2
         times a gear ratio of ~100 squared). -->
    <joint armature="0.08" damping="1.0" limited="true"/>
    <!-- Robot geoms collide with the floor only (contype 0, conaffinity 1; the floor has
         contype 1): legs never push on each other, so the feet may pass close. -->
    <geom contype="0" conaffinity="1" condim="3" friction="1.0 0.005 0.0001"
          solref="0.01 1" solimp="0.95 0.99 0.001" rgba="0.55 0.6 0.68 1"/>
    <!-- Joint servos: MuJoCo position actuators, force = kp (ctrl - q) - kv qdot, limited
         to the motor's peak torque (forcerange). The controller adds its feed-forward
         torque through ctrl (ctrl = q_target + tau_ff / kp), so ctrl is not limited. -->
    <position ctrllimited="false" forcelimited="true"/>
    <default class="hip_yaw">
      <joint axis="0 0 1" range="-0.8 0.8" armature="0.05"/>
      <position kp="600" kv="12" forcerange="-120 120"/>
    </default>
    <default class="hip_roll">
      <joint axis="1 0 0" range="-0.5 0.5"/>
      <position kp="1500" kv="30" forcerange="-250 250"/>
    </default>
    <default class="hip_pitch">
      <joint axis="0 1 0" range="-1.8 0.6"/>
      <position kp="1500" kv="30" forcerange="-250 250"/>
    </default>
    <default class="knee">
      <joint axis="0 1 0" range="0.05 2.3" armature="0.12"/>
      <position kp="1500" kv="30" forcerange="-300 300"/>
    </default>
    <default class="ankle_pitch">
      <joint axis="0 1 0" range="-0.9 0.7" armature="0.05"/>
      <position kp="800" kv="16" forcerange="-150 150"/>
    </default>
    <default class="ankle_roll">
      <joint axis="1 0 0" range="-0.4 0.4" armature="0.03"/>
      <position kp="600" kv="12" forcerange="-80 80"/>
    </default>
    <default class="sole">
      <!-- The sole: a box whose four bottom corners touch the floor (box-plane contact),
           so a flat foot gets a stable four-point support and the centre of pressure can
           move anywhere on the 0.2 x 0.1 m rectangle. -->
      <geom type="box" size="0.1 0.05 0.015" pos="0 0 -0.055" rgba="0.25 0.25 0.3 1"/>
    </default>
  </default>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.7 0.85" rgb2="0.95 0.95 1"
             width="256" height="1536"/>
    <texture name="grid" type="2d" builtin="checker" width="512" height="512"
             rgb1="0.82 0.84 0.86" rgb2="0.72 0.74 0.77"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" contype="1"
          conaffinity="0"/>

    <body name="torso" pos="0 0 0.68123">
      <freejoint name="root"/>
      <!-- Pelvis, trunk, head and both arms; the CoM height puts the whole-body CoM at
           0.80 m in the stand keyframe. -->
      <inertial pos="-0.0148 0 0.2144" mass="48" diaginertia="2.0 1.7 0.9"/>
      <geom name="pelvis" type="box" size="0.09 0.15 0.06" pos="0 0 0.02"/>
      <geom name="trunk" type="box" size="0.11 0.16 0.2" pos="0 0 0.3"/>
      <geom name="head" type="sphere" size="0.1" pos="0 0 0.62"/>
      <geom name="left_arm" type="capsule" size="0.04" fromto="0 0.21 0.46 0 0.23 0.12"/>
      <geom name="right_arm" type="capsule" size="0.04" fromto="0 -0.21 0.46 0 -0.23 0.12"/>
      <site name="imu" pos="0 0 0.2"/>

      <body name="left_hip_yaw_link" pos="0 0.1 0">
        <joint name="left_hip_yaw" class="hip_yaw"/>
        <inertial pos="0 0 -0.02" mass="0.6" diaginertia="0.001 0.001 0.001"/>
        <body name="left_hip_roll_link" pos="0 0 -0.05">
          <joint name="left_hip_roll" class="hip_roll"/>
          <inertial pos="0 0 0" mass="0.8" diaginertia="0.0015 0.0015 0.0012"/>
          <body name="left_thigh">
            <joint name="left_hip_pitch" class="hip_pitch"/>
            <inertial pos="0 0 -0.14" mass="2.4" diaginertia="0.028 0.028 0.004"/>
            <geom name="left_thigh" type="capsule" size="0.05" fromto="0 0 -0.04 0 0 -0.30"/>
            <body name="left_shank" pos="0 0 -0.34">
              <joint name="left_knee" class="knee"/>
              <inertial pos="0 0 -0.13" mass="1.4" diaginertia="0.016 0.016 0.002"/>
              <geom name="left_shank" type="capsule" size="0.04"
                    fromto="0 0 -0.03 0 0 -0.30"/>
              <body name="left_ankle_link" pos="0 0 -0.34">
                <joint name="left_ankle_pitch" class="ankle_pitch"/>
                <inertial pos="0 0 0" mass="0.2" diaginertia="0.0002 0.0002 0.0002"/>
                <body name="left_foot">
                  <joint name="left_ankle_roll" class="ankle_roll"/>
                  <inertial pos="0 0 -0.05" mass="0.6" diaginertia="0.0008 0.0022 0.0026"/>
                  <geom name="left_sole" class="sole"/>
                  <site name="left_sole" pos="0 0 -0.07"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <body name="right_hip_yaw_link" pos="0 -0.1 0">
        <joint name="right_hip_yaw" class="hip_yaw"/>
        <inertial pos="0 0 -0.02" mass="0.6" diaginertia="0.001 0.001 0.001"/>
        <body name="right_hip_roll_link" pos="0 0 -0.05">
          <joint name="right_hip_roll" class="hip_roll"/>
          <inertial pos="0 0 0" mass="0.8" diaginertia="0.0015 0.0015 0.0012"/>
          <body name="right_thigh">
            <joint name="right_hip_pitch" class="hip_pitch"/>
            <inertial pos="0 0 -0.14" mass="2.4" diaginertia="0.028 0.028 0.004"/>
            <geom name="right_thigh" type="capsule" size="0.05" fromto="0 0 -0.04 0 0 -0.30"/>
            <body name="right_shank" pos="0 0 -0.34">
              <joint name="right_knee" class="knee"/>
              <inertial pos="0 0 -0.13" mass="1.4" diaginertia="0.016 0.016 0.002"/>
              <geom name="right_shank" type="capsule" size="0.04"
                    fromto="0 0 -0.03 0 0 -0.30"/>
              <body name="right_ankle_link" pos="0 0 -0.34">
                <joint name="right_ankle_pitch" class="ankle_pitch"/>
                <inertial pos="0 0 0" mass="0.2" diaginertia="0.0002 0.0002 0.0002"/>
                <body name="right_foot">
                  <joint name="right_ankle_roll" class="ankle_roll"/>
                  <inertial pos="0 0 -0.05" mass="0.6" diaginertia="0.0008 0.0022 0.0026"/>
                  <geom name="right_sole" class="sole"/>
                  <site name="right_sole" pos="0 0 -0.07"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="left_hip_yaw" joint="left_hip_yaw" class="hip_yaw"/>
    <position name="left_hip_roll" joint="left_hip_roll" class="hip_roll"/>
    <position name="left_hip_pitch" joint="left_hip_pitch" class="hip_pitch"/>
    <position name="left_knee" joint="left_knee" class="knee"/>
    <position name="left_ankle_pitch" joint="left_ankle_pitch" class="ankle_pitch"/>
    <position name="left_ankle_roll" joint="left_ankle_roll" class="ankle_roll"/>
    <position name="right_hip_yaw" joint="right_hip_yaw" class="hip_yaw"/>
    <position name="right_hip_roll" joint="right_hip_roll" class="hip_roll"/>
    <position name="right_hip_pitch" joint="right_hip_pitch" class="hip_pitch"/>
    <position name="right_knee" joint="right_knee" class="knee"/>
    <position name="right_ankle_pitch" joint="right_ankle_pitch" class="ankle_pitch"/>
    <position name="right_ankle_roll" joint="right_ankle_roll" class="ankle_roll"/>
  </actuator>

  <sensor>
    <subtreecom name="com" body="torso"/>
    <subtreelinvel name="com_velocity" body="torso"/>
  </sensor>

  <keyframe>
    <!-- Standing on both soles at x = 0, feet 0.2 m apart, knees bent. -->
    <key name="stand"
         qpos="0 0 0.68123 1 0 0 0
               0 0 -0.6 1.2 -0.6 0
               0 0 -0.6 1.2 -0.6 0"
         ctrl="0 0 -0.6 1.2 -0.6 0 0 0 -0.6 1.2 -0.6 0"/>
  </keyframe>
</mujoco>
