<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="DrillString"
  guid="{b19c5a56-eafb-4b3f-94c5-07eaa3ecfa87}"
  description="Torsional dynamics of a deep drill string, off bottom or with a given torque at the bit (Auriol, Shor, Niculescu, Kazemi, eqs. 1-7): wave equation in Riemann invariants on an exact characteristic grid, Coulomb side-force friction as an inclusion, multi-section string, normal force from a well survey, PI top drive or an imposed top-drive speed"
  author="drill-string friction estimation project"
  version="0.1.0"
  generationTool="hand-written XML; C variable table generated from it by fmu_src/gen_vars.py"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="DrillString"
    canHandleVariableCommunicationStepSize="true"
    canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false">
    <SourceFiles>
      <File name="fmu_instance.c"/>
      <File name="drillstring.c"/>
      <File name="survey.c"/>
      <File name="topdrive.c"/>
      <File name="rig.c"/>
      <File name="model_common.c"/>
      <File name="drillstring_model.c"/>
    </SourceFiles>
  </CoSimulation>

  <UnitDefinitions>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="Pa">
      <BaseUnit kg="1" m="-1" s="-2"/>
    </Unit>
    <Unit name="kg/m3">
      <BaseUnit kg="1" m="-3"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit rad="1" s="-1"/>
      <DisplayUnit name="rpm" factor="9.549296585513721"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
      <DisplayUnit name="kN.m" factor="0.001"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1"/>
    </Unit>
    <Unit name="J">
      <BaseUnit kg="1" m="2" s="-2"/>
      <DisplayUnit name="kJ" factor="0.001"/>
    </Unit>
  </UnitDefinitions>

  <TypeDefinitions>
    <SimpleType name="AngularVelocity">
      <Real quantity="AngularVelocity" unit="rad/s" displayUnit="rpm"/>
    </SimpleType>
    <SimpleType name="Torque">
      <Real quantity="Torque" unit="N.m" displayUnit="kN.m"/>
    </SimpleType>
    <SimpleType name="NormalForceModel">
      <Enumeration>
        <Item name="gravity" value="0" description="F_N = g*rho*A*sin(inc): no buoyancy, no tension (the authors' choice)"/>
        <Item name="softString" value="1" description="Johancsik soft string: tension and curvature, buoyed weight"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="ControlMode">
      <Enumeration>
        <Item name="pi" value="0" description="PI speed controller on the filtered omega_sp"/>
        <Item name="torqueInput" value="1" description="Motor torque from the input tau_m_in"/>
        <Item name="softTorque" value="2" description="PI speed controller whose reference is lowered by the surface torque band-passed around the stick-slip frequency over softTorqueImpedance: the top drive absorbs torsional waves near that frequency"/>
        <Item name="zTorque" value="3" description="PI speed controller whose reference is lowered by the high-passed surface torque over zTorqueImpedance: the top drive answers the string with the pipe's characteristic impedance, a wave absorber"/>
        <Item name="switching" value="4" description="Paper section VI-B: pi (stage 1, breaks the string free) until every node rotates faster than omega_c, then zTorque (stage 2: constant mu_k disturbance, the waves absorbed); controlStage tells which"/>
        <Item name="speedInput" value="5" description="Top-drive speed from the input omega_td_in (a measured speed trace), imposed at the top of the string instead of the top drive's equation; tau_m is the motor torque the top drive's balance implies, tau_surface + J_TD*d(omega_td)/dt"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Initialisation: grid, solver step, survey used"/>
    <Category name="logStatusWarning" description="Warnings"/>
    <Category name="logStatusError" description="Errors: bad parameters, bad calls"/>
    <Category name="logCalls" description="FMI function calls"/>
  </LogCategories>

  <DefaultExperiment startTime="0.0" stopTime="120.0" stepSize="0.01"/>

  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="bitDepth" valueReference="1" causality="parameter" variability="fixed"
      description="Measured depth of the bit (off bottom); the drill pipe fills it above the lower sections">
      <Real unit="m" min="1.0" max="20000.0" start="2500.0"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="pipe.od" valueReference="11" causality="parameter" variability="fixed"
      description="Outer diameter of the drill pipe; contact radius r_o = od/2">
      <Real unit="m" min="0.0" max="2.0" start="0.146529"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="pipe.id" valueReference="12" causality="parameter" variability="fixed"
      description="Inner diameter of the drill pipe">
      <Real unit="m" min="0.0" max="2.0" start="0.123024"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="pipe.G" valueReference="13" causality="parameter" variability="fixed"
      description="Shear modulus of the drill pipe (effective, tool joints included)">
      <Real unit="Pa" min="0.0" max="10000000000000.0" start="61000000000.0"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="pipe.rho" valueReference="14" causality="parameter" variability="fixed"
      description="Density of the drill pipe">
      <Real unit="kg/m3" min="0.0" max="100000.0" start="7850.0"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="bha.length" valueReference="20" causality="parameter" variability="fixed"
      description="Length of the bottom-hole assembly (one equivalent section above the bit)">
      <Real unit="m" min="0.0" max="20000.0" start="230.0"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="bha.od" valueReference="21" causality="parameter" variability="fixed"
      description="Outer diameter of the bottom-hole assembly (one equivalent section above the bit); contact radius r_o = od/2">
      <Real unit="m" min="0.0" max="2.0" start="0.2019"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="bha.id" valueReference="22" causality="parameter" variability="fixed"
      description="Inner diameter of the bottom-hole assembly (one equivalent section above the bit)">
      <Real unit="m" min="0.0" max="2.0" start="0.1079"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="bha.G" valueReference="23" causality="parameter" variability="fixed"
      description="Shear modulus of the bottom-hole assembly (one equivalent section above the bit) (effective, tool joints included)">
      <Real unit="Pa" min="0.0" max="10000000000000.0" start="67000000000.0"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="bha.rho" valueReference="24" causality="parameter" variability="fixed"
      description="Density of the bottom-hole assembly (one equivalent section above the bit)">
      <Real unit="kg/m3" min="0.0" max="100000.0" start="7850.0"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="nMidSections" valueReference="30" causality="parameter" variability="fixed"
      description="Number of sections between the drill pipe and the BHA (midSection[1] is the uppermost)">
      <Integer min="0" max="6" start="0"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="midSection[1].length" valueReference="40" causality="parameter" variability="fixed"
      description="Length of the intermediate section 1 (used when nMidSections >= 1)">
      <Real unit="m" min="0.0" max="20000.0" start="100.0"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="midSection[1].od" valueReference="41" causality="parameter" variability="fixed"
      description="Outer diameter of the intermediate section 1 (used when nMidSections >= 1); contact radius r_o = od/2">
      <Real unit="m" min="0.0" max="2.0" start="0.127"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="midSection[1].id" valueReference="42" causality="parameter" variability="fixed"
      description="Inner diameter of the intermediate section 1 (used when nMidSections >= 1)">
      <Real unit="m" min="0.0" max="2.0" start="0.0762"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="midSection[1].G" valueReference="43" causality="parameter" variability="fixed"
      description="Shear modulus of the intermediate section 1 (used when nMidSections >= 1) (effective, tool joints included)">
      <Real unit="Pa" min="0.0" max="10000000000000.0" start="61000000000.0"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="midSection[1].rho" valueReference="44" causality="parameter" variability="fixed"
      description="Density of the intermediate section 1 (used when nMidSections >= 1)">
      <Real unit="kg/m3" min="0.0" max="100000.0" start="7850.0"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="midSection[2].length" valueReference="50" causality="parameter" variability="fixed"
      description="Length of the intermediate section 2 (used when nMidSections >= 2)">
      <Real unit="m" min="0.0" max="20000.0" start="100.0"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="midSection[2].od" valueReference="51" causality="parameter" variability="fixed"
      description="Outer diameter of the intermediate section 2 (used when nMidSections >= 2); contact radius r_o = od/2">
      <Real unit="m" min="0.0" max="2.0" start="0.127"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="midSection[2].id" valueReference="52" causality="parameter" variability="fixed"
      description="Inner diameter of the intermediate section 2 (used when nMidSections >= 2)">
      <Real unit="m" min="0.0" max="2.0" start="0.0762"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="midSection[2].G" valueReference="53" causality="parameter" variability="fixed"
      description="Shear modulus of the intermediate section 2 (used when nMidSections >= 2) (effective, tool joints included)">
      <Real unit="Pa" min="0.0" max="10000000000000.0" start="61000000000.0"/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="midSection[2].rho" valueReference="54" causality="parameter" variability="fixed"
      description="Density of the intermediate section 2 (used when nMidSections >= 2)">
      <Real unit="kg/m3" min="0.0" max="100000.0" start="7850.0"/>
    </ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="midSection[3].length" valueReference="60" causality="parameter" variability="fixed"
      description="Length of the intermediate section 3 (used when nMidSections >= 3)">
      <Real unit="m" min="0.0" max="20000.0" start="100.0"/>
    </ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="midSection[3].od" valueReference="61" causality="parameter" variability="fixed"
      description="Outer diameter of the intermediate section 3 (used when nMidSections >= 3); contact radius r_o = od/2">
      <Real unit="m" min="0.0" max="2.0" start="0.127"/>
    </ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="midSection[3].id" valueReference="62" causality="parameter" variability="fixed"
      description="Inner diameter of the intermediate section 3 (used when nMidSections >= 3)">
      <Real unit="m" min="0.0" max="2.0" start="0.0762"/>
    </ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="midSection[3].G" valueReference="63" causality="parameter" variability="fixed"
      description="Shear modulus of the intermediate section 3 (used when nMidSections >= 3) (effective, tool joints included)">
      <Real unit="Pa" min="0.0" max="10000000000000.0" start="61000000000.0"/>
    </ScalarVariable>
    <!-- 26 -->
    <ScalarVariable name="midSection[3].rho" valueReference="64" causality="parameter" variability="fixed"
      description="Density of the intermediate section 3 (used when nMidSections >= 3)">
      <Real unit="kg/m3" min="0.0" max="100000.0" start="7850.0"/>
    </ScalarVariable>
    <!-- 27 -->
    <ScalarVariable name="midSection[4].length" valueReference="70" causality="parameter" variability="fixed"
      description="Length of the intermediate section 4 (used when nMidSections >= 4)">
      <Real unit="m" min="0.0" max="20000.0" start="100.0"/>
    </ScalarVariable>
    <!-- 28 -->
    <ScalarVariable name="midSection[4].od" valueReference="71" causality="parameter" variability="fixed"
      description="Outer diameter of the intermediate section 4 (used when nMidSections >= 4); contact radius r_o = od/2">
      <Real unit="m" min="0.0" max="2.0" start="0.127"/>
    </ScalarVariable>
    <!-- 29 -->
    <ScalarVariable name="midSection[4].id" valueReference="72" causality="parameter" variability="fixed"
      description="Inner diameter of the intermediate section 4 (used when nMidSections >= 4)">
      <Real unit="m" min="0.0" max="2.0" start="0.0762"/>
    </ScalarVariable>
    <!-- 30 -->
    <ScalarVariable name="midSection[4].G" valueReference="73" causality="parameter" variability="fixed"
      description="Shear modulus of the intermediate section 4 (used when nMidSections >= 4) (effective, tool joints included)">
      <Real unit="Pa" min="0.0" max="10000000000000.0" start="61000000000.0"/>
    </ScalarVariable>
    <!-- 31 -->
    <ScalarVariable name="midSection[4].rho" valueReference="74" causality="parameter" variability="fixed"
      description="Density of the intermediate section 4 (used when nMidSections >= 4)">
      <Real unit="kg/m3" min="0.0" max="100000.0" start="7850.0"/>
    </ScalarVariable>
    <!-- 32 -->
    <ScalarVariable name="midSection[5].length" valueReference="80" causality="parameter" variability="fixed"
      description="Length of the intermediate section 5 (used when nMidSections >= 5)">
      <Real unit="m" min="0.0" max="20000.0" start="100.0"/>
    </ScalarVariable>
    <!-- 33 -->
    <ScalarVariable name="midSection[5].od" valueReference="81" causality="parameter" variability="fixed"
      description="Outer diameter of the intermediate section 5 (used when nMidSections >= 5); contact radius r_o = od/2">
      <Real unit="m" min="0.0" max="2.0" start="0.127"/>
    </ScalarVariable>
    <!-- 34 -->
    <ScalarVariable name="midSection[5].id" valueReference="82" causality="parameter" variability="fixed"
      description="Inner diameter of the intermediate section 5 (used when nMidSections >= 5)">
      <Real unit="m" min="0.0" max="2.0" start="0.0762"/>
    </ScalarVariable>
    <!-- 35 -->
    <ScalarVariable name="midSection[5].G" valueReference="83" causality="parameter" variability="fixed"
      description="Shear modulus of the intermediate section 5 (used when nMidSections >= 5) (effective, tool joints included)">
      <Real unit="Pa" min="0.0" max="10000000000000.0" start="61000000000.0"/>
    </ScalarVariable>
    <!-- 36 -->
    <ScalarVariable name="midSection[5].rho" valueReference="84" causality="parameter" variability="fixed"
      description="Density of the intermediate section 5 (used when nMidSections >= 5)">
      <Real unit="kg/m3" min="0.0" max="100000.0" start="7850.0"/>
    </ScalarVariable>
    <!-- 37 -->
    <ScalarVariable name="midSection[6].length" valueReference="90" causality="parameter" variability="fixed"
      description="Length of the intermediate section 6 (used when nMidSections >= 6)">
      <Real unit="m" min="0.0" max="20000.0" start="100.0"/>
    </ScalarVariable>
    <!-- 38 -->
    <ScalarVariable name="midSection[6].od" valueReference="91" causality="parameter" variability="fixed"
      description="Outer diameter of the intermediate section 6 (used when nMidSections >= 6); contact radius r_o = od/2">
      <Real unit="m" min="0.0" max="2.0" start="0.127"/>
    </ScalarVariable>
    <!-- 39 -->
    <ScalarVariable name="midSection[6].id" valueReference="92" causality="parameter" variability="fixed"
      description="Inner diameter of the intermediate section 6 (used when nMidSections >= 6)">
      <Real unit="m" min="0.0" max="2.0" start="0.0762"/>
    </ScalarVariable>
    <!-- 40 -->
    <ScalarVariable name="midSection[6].G" valueReference="93" causality="parameter" variability="fixed"
      description="Shear modulus of the intermediate section 6 (used when nMidSections >= 6) (effective, tool joints included)">
      <Real unit="Pa" min="0.0" max="10000000000000.0" start="61000000000.0"/>
    </ScalarVariable>
    <!-- 41 -->
    <ScalarVariable name="midSection[6].rho" valueReference="94" causality="parameter" variability="fixed"
      description="Density of the intermediate section 6 (used when nMidSections >= 6)">
      <Real unit="kg/m3" min="0.0" max="100000.0" start="7850.0"/>
    </ScalarVariable>
    <!-- 42 -->
    <ScalarVariable name="mu_s" valueReference="100" causality="parameter" variability="fixed"
      description="Static side-force friction factor (steel on casing or rock: about 0.1-0.6; above 1 is not a friction factor a well shows)">
      <Real min="0.0" max="1.0" start="0.34"/>
    </ScalarVariable>
    <!-- 43 -->
    <ScalarVariable name="mu_k" valueReference="101" causality="parameter" variability="fixed"
      description="Kinetic side-force friction factor (at most mu_s)">
      <Real min="0.0" max="1.0" start="0.187"/>
    </ScalarVariable>
    <!-- 44 -->
    <ScalarVariable name="omega_c" valueReference="102" causality="parameter" variability="fixed"
      description="Half width of the stick band: static friction applies where |omega| &lt; omega_c">
      <Real declaredType="AngularVelocity" min="0.0" max="1000.0" start="1.4660765716752366"/>
    </ScalarVariable>
    <!-- 45 -->
    <ScalarVariable name="k_t" valueReference="103" causality="parameter" variability="fixed"
      description="Viscous torsional damping: d(omega)/dt = -k_t*omega from damping alone">
      <Real unit="1/s" min="0.0" max="1000.0" start="0.1"/>
    </ScalarVariable>
    <!-- 46 -->
    <ScalarVariable name="normalForceModel" valueReference="104" causality="parameter" variability="fixed"
      description="Contact normal force from the survey: gravity (g*rho*A*sin(inc), no buoyancy) or softString (Johancsik, tension and curvature, buoyed by mudDensity)">
      <Enumeration declaredType="NormalForceModel" start="0"/>
    </ScalarVariable>
    <!-- 47 -->
    <ScalarVariable name="mudDensity" valueReference="105" causality="parameter" variability="fixed"
      description="Mud density for the buoyed weight (softString model only)">
      <Real unit="kg/m3" min="0.0" max="100000.0" start="1200.0"/>
    </ScalarVariable>
    <!-- 48 -->
    <ScalarVariable name="surveyFile" valueReference="106" causality="parameter" variability="fixed"
      description="Survey CSV (MD m, inclination deg, azimuth deg per line); a relative path is looked up in the resources folder first; empty = the built-in Well B survey">
      <String start=""/>
    </ScalarVariable>
    <!-- 49 -->
    <ScalarVariable name="nCells" valueReference="107" causality="parameter" variability="fixed"
      description="Requested number of grid steps along the string; the solver step is 0.01 s divided by an even integer chosen to match it (see nNodes, solverStep)">
      <Integer min="16" max="400000" start="1000"/>
    </ScalarVariable>
    <!-- 50 -->
    <ScalarVariable name="J_TD" valueReference="120" causality="parameter" variability="fixed"
      description="Top-drive inertia">
      <Real unit="kg.m2" min="0.0" max="1000000000.0" start="2900.0"/>
    </ScalarVariable>
    <!-- 51 -->
    <ScalarVariable name="kp" valueReference="121" causality="parameter" variability="fixed"
      description="Proportional gain of the top-drive PI speed controller">
      <Real unit="N.m.s/rad" min="0.0" max="1000000000000.0" start="38000.0"/>
    </ScalarVariable>
    <!-- 52 -->
    <ScalarVariable name="ki" valueReference="122" causality="parameter" variability="fixed"
      description="Integral gain of the top-drive PI speed controller">
      <Real unit="N.m/rad" min="0.0" max="1000000000000.0" start="100000.0"/>
    </ScalarVariable>
    <!-- 53 -->
    <ScalarVariable name="setpointTimeConstant" valueReference="123" causality="parameter" variability="fixed"
      description="Time constant of the first-order set-point filter (from 0 at t = 0); 0 = no filter">
      <Real unit="s" min="0.0" max="1000000.0" start="1.0"/>
    </ScalarVariable>
    <!-- 54 -->
    <ScalarVariable name="controlMode" valueReference="124" causality="parameter" variability="fixed"
      description="pi: the PI controller drives the top drive to omega_sp; torqueInput: the motor torque is tau_m_in; softTorque, zTorque: stick-slip mitigation by torque feedback into the PI's reference; switching: pi until the whole string is kinetic, then zTorque; speedInput: the top drive's speed is omega_td_in">
      <Enumeration declaredType="ControlMode" start="0"/>
    </ScalarVariable>
    <!-- 55 -->
    <ScalarVariable name="probe[1].fraction" valueReference="131" causality="parameter" variability="fixed"
      description="Position of probe 1 as a fraction of the bit depth (0 = top, 1 = bit)">
      <Real min="0.0" max="1.0" start="0.25"/>
    </ScalarVariable>
    <!-- 56 -->
    <ScalarVariable name="probe[2].fraction" valueReference="132" causality="parameter" variability="fixed"
      description="Position of probe 2 as a fraction of the bit depth (0 = top, 1 = bit)">
      <Real min="0.0" max="1.0" start="0.5"/>
    </ScalarVariable>
    <!-- 57 -->
    <ScalarVariable name="probe[3].fraction" valueReference="133" causality="parameter" variability="fixed"
      description="Position of probe 3 as a fraction of the bit depth (0 = top, 1 = bit)">
      <Real min="0.0" max="1.0" start="0.75"/>
    </ScalarVariable>
    <!-- 58 -->
    <ScalarVariable name="omega_sp" valueReference="200" causality="input" variability="continuous"
      description="Top-drive speed set-point (controlMode = pi)">
      <Real declaredType="AngularVelocity" min="-1000.0" max="1000.0" start="6.283185307179586"/>
    </ScalarVariable>
    <!-- 59 -->
    <ScalarVariable name="tau_m_in" valueReference="201" causality="input" variability="continuous"
      description="Motor torque (controlMode = torqueInput)">
      <Real declaredType="Torque" min="-1000000000.0" max="1000000000.0" start="0.0"/>
    </ScalarVariable>
    <!-- 60 -->
    <ScalarVariable name="omega_td" valueReference="300" causality="output" variability="continuous"
      description="Top-drive speed">
      <Real declaredType="AngularVelocity"/>
    </ScalarVariable>
    <!-- 61 -->
    <ScalarVariable name="tau_m" valueReference="301" causality="output" variability="continuous"
      description="Motor torque applied over the last solver step (speedInput: the torque the top drive's balance implies over it, tau_surface + J_TD*(change of omega_td)/solverStep, tau_surface held over the step as the top drive's explicit step holds it in the other modes)">
      <Real declaredType="Torque"/>
    </ScalarVariable>
    <!-- 62 -->
    <ScalarVariable name="tau_surface" valueReference="302" causality="output" variability="continuous"
      description="Torque at the top of the string tau(t,0) (a torque sub)">
      <Real declaredType="Torque"/>
    </ScalarVariable>
    <!-- 63 -->
    <ScalarVariable name="omega_bit" valueReference="303" causality="output" variability="continuous"
      description="Bit speed">
      <Real declaredType="AngularVelocity"/>
    </ScalarVariable>
    <!-- 64 -->
    <ScalarVariable name="stuck_fraction" valueReference="304" causality="output" variability="continuous"
      description="Share of the string length with |omega| &lt; omega_c">
      <Real/>
    </ScalarVariable>
    <!-- 65 -->
    <ScalarVariable name="min_omega" valueReference="305" causality="output" variability="continuous"
      description="Signed minimum of omega over the string (kinematic mode everywhere: min_omega &gt; omega_c)">
      <Real declaredType="AngularVelocity"/>
    </ScalarVariable>
    <!-- 66 -->
    <ScalarVariable name="energy" valueReference="306" causality="output" variability="continuous"
      description="Mechanical energy of string and top drive (kinetic + strain + 1/2*J_TD*omega_td^2)">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- 67 -->
    <ScalarVariable name="probe[1].omega" valueReference="311" causality="output" variability="continuous"
      description="Speed at probe 1">
      <Real declaredType="AngularVelocity"/>
    </ScalarVariable>
    <!-- 68 -->
    <ScalarVariable name="probe[2].omega" valueReference="312" causality="output" variability="continuous"
      description="Speed at probe 2">
      <Real declaredType="AngularVelocity"/>
    </ScalarVariable>
    <!-- 69 -->
    <ScalarVariable name="probe[3].omega" valueReference="313" causality="output" variability="continuous"
      description="Speed at probe 3">
      <Real declaredType="AngularVelocity"/>
    </ScalarVariable>
    <!-- 70 -->
    <ScalarVariable name="probe[1].tau" valueReference="321" causality="output" variability="continuous"
      description="Torque at probe 1">
      <Real declaredType="Torque"/>
    </ScalarVariable>
    <!-- 71 -->
    <ScalarVariable name="probe[2].tau" valueReference="322" causality="output" variability="continuous"
      description="Torque at probe 2">
      <Real declaredType="Torque"/>
    </ScalarVariable>
    <!-- 72 -->
    <ScalarVariable name="probe[3].tau" valueReference="323" causality="output" variability="continuous"
      description="Torque at probe 3">
      <Real declaredType="Torque"/>
    </ScalarVariable>
    <!-- 73 -->
    <ScalarVariable name="solverStep" valueReference="400" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Internal solver step dt (divides 0.01 s)">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- 74 -->
    <ScalarVariable name="nNodes" valueReference="401" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Grid nodes along the string (nodes = grid steps + 1)">
      <Integer/>
    </ScalarVariable>
    <!-- 75 -->
    <ScalarVariable name="stringLengthModel" valueReference="402" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="String length the waves see: each section rounded to whole grid steps of its own c*dt">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 76 -->
    <ScalarVariable name="travelTime" valueReference="403" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Wave travel time from top to bit on the grid">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- 77 -->
    <ScalarVariable name="probe[1].md" valueReference="411" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Measured depth of the grid node probe 1 reads">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 78 -->
    <ScalarVariable name="probe[2].md" valueReference="412" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Measured depth of the grid node probe 2 reads">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 79 -->
    <ScalarVariable name="probe[3].md" valueReference="413" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Measured depth of the grid node probe 3 reads">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 80 -->
    <ScalarVariable name="zTorqueImpedance" valueReference="125" causality="parameter" variability="fixed"
      description="zTorque and switching stage 2: the top drive's speed reference is lowered by the high-passed surface torque over this impedance (admittance 1/Z); 0 = the drill pipe's characteristic impedance J*sqrt(G*rho) (see pipeImpedance)">
      <Real unit="N.m.s/rad" min="0.0" max="1000000000000.0" start="0.0"/>
    </ScalarVariable>
    <!-- 81 -->
    <ScalarVariable name="zTorqueCutoff" valueReference="126" causality="parameter" variability="fixed"
      description="zTorque and switching stage 2: corner of the first-order high-pass on the surface torque fed back (below it the PI holds the mean speed); 0 = a quarter of the string's lowest torsional mode (see torsionalModeFrequency)">
      <Real unit="rad/s" min="0.0" max="1000.0" start="0.0"/>
    </ScalarVariable>
    <!-- 82 -->
    <ScalarVariable name="softTorqueImpedance" valueReference="127" causality="parameter" variability="fixed"
      description="softTorque: the speed reference is lowered by the band-passed surface torque over this impedance; 0 = the drill pipe's characteristic impedance (see pipeImpedance)">
      <Real unit="N.m.s/rad" min="0.0" max="1000000000000.0" start="0.0"/>
    </ScalarVariable>
    <!-- 83 -->
    <ScalarVariable name="softTorqueFrequency" valueReference="128" causality="parameter" variability="fixed"
      description="softTorque: centre of the band-pass on the surface torque; 0 = the string's lowest torsional mode with the top held (see torsionalModeFrequency)">
      <Real unit="rad/s" min="0.0" max="1000.0" start="0.0"/>
    </ScalarVariable>
    <!-- 84 -->
    <ScalarVariable name="softTorqueDamping" valueReference="129" causality="parameter" variability="fixed"
      description="softTorque: relative damping of the second-order band-pass 2*d*w0*s/(s^2 + 2*d*w0*s + w0^2) (gain 1 at its centre w0)">
      <Real min="0.0" max="100.0" start="1.0"/>
    </ScalarVariable>
    <!-- 85 -->
    <ScalarVariable name="controlStage" valueReference="307" causality="output" variability="discrete"
      description="controlMode = switching: 1 while breaking free (pi), 2 while every node rotates faster than omega_c (zTorque); 0 in the other modes (a Real, as every output: importers and the harness sample it alike)">
      <Real/>
    </ScalarVariable>
    <!-- 86 -->
    <ScalarVariable name="stageSwitches" valueReference="308" causality="output" variability="discrete"
      description="controlMode = switching: number of stage changes so far (odd while in stage 2)">
      <Real/>
    </ScalarVariable>
    <!-- 87 -->
    <ScalarVariable name="pipeImpedance" valueReference="404" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Characteristic torsional impedance of the top section (the drill pipe), J*sqrt(G*rho)">
      <Real unit="N.m.s/rad"/>
    </ScalarVariable>
    <!-- 88 -->
    <ScalarVariable name="torsionalModeFrequency" valueReference="405" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Lowest torsional natural frequency of the string with the top held and the bit free">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- 89 -->
    <ScalarVariable name="omega_td_in" valueReference="202" causality="input" variability="continuous"
      description="Top-drive speed imposed at the top of the string (controlMode = speedInput). Interpolated, not held: the value set before the communication step from t to t+h is the speed at t+h, reached linearly from the top drive's speed at t (at rest at the start time), so its derivative over the step is (omega_td_in - omega_td(t))/h; a replay of a sampled trace sets the sample of t+h, a master that sets the latest measurement (of t) gets the trace one communication step late">
      <Real declaredType="AngularVelocity" min="-1000.0" max="1000.0" start="0.0"/>
    </ScalarVariable>
    <!-- 90 -->
    <ScalarVariable name="tau_bit" valueReference="203" causality="input" variability="continuous"
      description="Torque at the bit: the boundary condition tau(t,L) = tau_bit, held over each communication step; 0 = off bottom (the default). Positive opposes forward rotation (the rock's resisting torque as the string transmits it to the bit: in steady forward rotation tau_surface is the off-bottom torque plus tau_bit). A given torque, not a bit-rock law: it acts whatever the bit's speed">
      <Real declaredType="Torque" min="-1000000000.0" max="1000000000.0" start="0.0"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="60" dependencies=""/>
      <Unknown index="61" dependencies=""/>
      <Unknown index="62" dependencies=""/>
      <Unknown index="63" dependencies=""/>
      <Unknown index="64" dependencies=""/>
      <Unknown index="65" dependencies=""/>
      <Unknown index="66" dependencies=""/>
      <Unknown index="67" dependencies=""/>
      <Unknown index="68" dependencies=""/>
      <Unknown index="69" dependencies=""/>
      <Unknown index="70" dependencies=""/>
      <Unknown index="71" dependencies=""/>
      <Unknown index="72" dependencies=""/>
      <Unknown index="85" dependencies=""/>
      <Unknown index="86" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="60"/>
      <Unknown index="61"/>
      <Unknown index="62"/>
      <Unknown index="63"/>
      <Unknown index="64"/>
      <Unknown index="65"/>
      <Unknown index="66"/>
      <Unknown index="67"/>
      <Unknown index="68"/>
      <Unknown index="69"/>
      <Unknown index="70"/>
      <Unknown index="71"/>
      <Unknown index="72"/>
      <Unknown index="73"/>
      <Unknown index="74"/>
      <Unknown index="75"/>
      <Unknown index="76"/>
      <Unknown index="77"/>
      <Unknown index="78"/>
      <Unknown index="79"/>
      <Unknown index="85"/>
      <Unknown index="86"/>
      <Unknown index="87"/>
      <Unknown index="88"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
