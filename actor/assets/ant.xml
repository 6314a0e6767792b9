<!-- rqf's Ant: a torso sphere on a free joint with four two-joint legs (hip about z, ankle in the leg's
     vertical plane). Geometry, masses and limits follow the standard MuJoCo Ant task (see FACTS.md section 2);
     the file itself is the project's own. Agent i of the 4x2 partition drives leg i+1 (hip_<i+1>, ankle_<i+1>).
     Leg directions: 1 = (+x,+y), 2 = (-x,+y), 3 = (-x,-y), 4 = (+x,-y). -->
<mujoco model="rqf_ant">
  <compiler angle="degree" coordinate="local" inertiafromgeom="true"/>
  <!-- RK4 at 10 ms; the environment steps it 5 times per env step (dt = 0.05 s). -->
  <option timestep="0.01" integrator="RK4"/>
  <!-- Small preallocations: ~0.55 MB per mjData instead of ~14 MB, with unchanged trajectories, so that
       many environments fit in one actor process. nuserdata stays 0: per-env state lives in AntEnv. -->
  <size nstack="20000" njmax="150" nconmax="50"/>

  <default>
    <joint armature="1" damping="1" limited="true"/>
    <!-- conaffinity 0 on every ant geom: the only contacts are ant-floor. -->
    <geom conaffinity="0" condim="3" density="5.0" friction="1 0.5 0.5" margin="0.01" rgba="0.8 0.6 0.4 1"/>
  </default>

  <worldbody>
    <light cutoff="100" diffuse="1 1 1" dir="0 0 -1.3" directional="true" exponent="1" pos="0 0 1.3"
           specular=".1 .1 .1"/>
    <geom name="floor" type="plane" pos="0 0 0" size="40 40 40" conaffinity="1" condim="3"
          rgba="0.7 0.7 0.75 1"/>

    <body name="torso" pos="0 0 0.75">
      <joint name="root" type="free" pos="0 0 0" limited="false" armature="0" damping="0" margin="0.01"/>
      <geom name="torso_geom" type="sphere" pos="0 0 0" size="0.25"/>

      <!-- leg 1, front left -->
      <body name="leg_1" pos="0 0 0">
        <geom name="leg_1_geom" type="capsule" fromto="0 0 0 0.2 0.2 0" size="0.08"/>
        <body name="aux_1" pos="0.2 0.2 0">
          <joint name="hip_1" type="hinge" pos="0 0 0" axis="0 0 1" range="-30 30"/>
          <geom name="aux_1_geom" type="capsule" fromto="0 0 0 0.2 0.2 0" size="0.08"/>
          <body name="foot_1" pos="0.2 0.2 0">
            <joint name="ankle_1" type="hinge" pos="0 0 0" axis="-1 1 0" range="30 70"/>
            <geom name="foot_1_geom" type="capsule" fromto="0 0 0 0.4 0.4 0" size="0.08"/>
          </body>
        </body>
      </body>

      <!-- leg 2, front right -->
      <body name="leg_2" pos="0 0 0">
        <geom name="leg_2_geom" type="capsule" fromto="0 0 0 -0.2 0.2 0" size="0.08"/>
        <body name="aux_2" pos="-0.2 0.2 0">
          <joint name="hip_2" type="hinge" pos="0 0 0" axis="0 0 1" range="-30 30"/>
          <geom name="aux_2_geom" type="capsule" fromto="0 0 0 -0.2 0.2 0" size="0.08"/>
          <body name="foot_2" pos="-0.2 0.2 0">
            <joint name="ankle_2" type="hinge" pos="0 0 0" axis="1 1 0" range="-70 -30"/>
            <geom name="foot_2_geom" type="capsule" fromto="0 0 0 -0.4 0.4 0" size="0.08"/>
          </body>
        </body>
      </body>

      <!-- leg 3, back left -->
      <body name="leg_3" pos="0 0 0">
        <geom name="leg_3_geom" type="capsule" fromto="0 0 0 -0.2 -0.2 0" size="0.08"/>
        <body name="aux_3" pos="-0.2 -0.2 0">
          <joint name="hip_3" type="hinge" pos="0 0 0" axis="0 0 1" range="-30 30"/>
          <geom name="aux_3_geom" type="capsule" fromto="0 0 0 -0.2 -0.2 0" size="0.08"/>
          <body name="foot_3" pos="-0.2 -0.2 0">
            <joint name="ankle_3" type="hinge" pos="0 0 0" axis="-1 1 0" range="-70 -30"/>
            <geom name="foot_3_geom" type="capsule" fromto="0 0 0 -0.4 -0.4 0" size="0.08"/>
          </body>
        </body>
      </body>

      <!-- leg 4, back right -->
      <body name="leg_4" pos="0 0 0">
        <geom name="leg_4_geom" type="capsule" fromto="0 0 0 0.2 -0.2 0" size="0.08"/>
        <body name="aux_4" pos="0.2 -0.2 0">
          <joint name="hip_4" type="hinge" pos="0 0 0" axis="0 0 1" range="-30 30"/>
          <geom name="aux_4_geom" type="capsule" fromto="0 0 0 0.2 -0.2 0" size="0.08"/>
          <body name="foot_4" pos="0.2 -0.2 0">
            <joint name="ankle_4" type="hinge" pos="0 0 0" axis="1 1 0" range="30 70"/>
            <geom name="foot_4_geom" type="capsule" fromto="0 0 0 0.4 -0.4 0" size="0.08"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- The standard Ant's actuator order (not the qpos order): the environment maps agents to actuators by
       name, so this order is an input detail, not an assumption of the code. -->
  <actuator>
    <motor name="hip_4" joint="hip_4" ctrllimited="true" ctrlrange="-1 1" gear="150"/>
    <motor name="ankle_4" joint="ankle_4" ctrllimited="true" ctrlrange="-1 1" gear="150"/>
    <motor name="hip_1" joint="hip_1" ctrllimited="true" ctrlrange="-1 1" gear="150"/>
    <motor name="ankle_1" joint="ankle_1" ctrllimited="true" ctrlrange="-1 1" gear="150"/>
    <motor name="hip_2" joint="hip_2" ctrllimited="true" ctrlrange="-1 1" gear="150"/>
    <motor name="ankle_2" joint="ankle_2" ctrllimited="true" ctrlrange="-1 1" gear="150"/>
    <motor name="hip_3" joint="hip_3" ctrllimited="true" ctrlrange="-1 1" gear="150"/>
    <motor name="ankle_3" joint="ankle_3" ctrllimited="true" ctrlrange="-1 1" gear="150"/>
  </actuator>
</mujoco>
