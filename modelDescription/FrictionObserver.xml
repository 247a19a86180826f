<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="FrictionObserver"
  guid="{5d0c3e91-7a42-4f1b-b8e6-2c9f0a41d7e3}"
  description="Adaptive friction observer (Auriol, Shor, Niculescu, Kazemi, section III, eqs. 8-13, Algorithm 1): a copy of the drill-string model in Riemann invariants driven by the measured motor torque, output injection of the top-drive speed error, switched adaptation laws for mu_s and mu_k on min |omega_hat| against omega_c; design in docs/observer.md"
  author="drill-string friction estimation project"
  version="0.1.0"
  generationTool="hand-written XML (parameter block shared with DrillString.xml); C variable table generated from it by fmu_src/gen_vars.py"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="FrictionObserver"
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
      <File name="observer.c"/>
      <File name="startup.c"/>
      <File name="model_common.c"/>
      <File name="friction_observer_model.c"/>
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
    <Unit name="rad2/s2">
      <BaseUnit rad="2" s="-2"/>
    </Unit>
    <Unit name="dB"/>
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
    <SimpleType name="StartupStatus">
      <Enumeration>
        <Item name="waiting" value="0" description="Recording the start-up; the adaptation settles until startupScanStart"/>
        <Item name="scanning" value="1" description="Replaying the start-up at fixed friction over a grid of mu_s"/>
        <Item name="refined" value="2" description="mu_s_hat is the stage's value (startupMuSFit weighted by startupWeight)"/>
        <Item name="notApplicable" value="3" description="The run did not start at rest, is too noisy, or no copy fits: mu_s_hat stays the static law's"/>
        <Item name="off" value="4" description="startupStage = false"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="EstimateStatus">
      <Enumeration>
        <Item name="ok" value="0" description="Every communication step so far the 0.01 s the estimates were calibrated for, and no sign of another coupling order"/>
        <Item name="stepOutsideCalibratedRange" value="1" description="A communication step other than 0.01 s (the harness's 100 Hz, where gains, start-up stage and accuracy were measured): coarser holds the inputs longer, finer changes the adaptation; the estimates and the start-up stage are outside their calibrated range"/>
        <Item name="inputOrderOutsideCalibration" value="2" description="A noise-free run from rest whose first top-drive speed is not the plant's 0: the inputs come one communication step fresher than in the calibration (a Gauss-Seidel master stepping the plant first; calibrated on a Jacobi master)"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Initialisation: grid, solver step, survey used, Coulomb scale"/>
    <Category name="logStatusWarning" description="Warnings"/>
    <Category name="logStatusError" description="Errors: bad parameters, bad calls"/>
    <Category name="logCalls" description="FMI function calls"/>
  </LogCategories>

  <DefaultExperiment startTime="0.0" stopTime="600.0" stepSize="0.01"/>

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
    <ScalarVariable name="omega_c" valueReference="102" causality="parameter" variability="fixed"
      description="Half width of the stick band (known to the observer, Table I): static friction applies where |omega| &lt; omega_c; the switch of (12)-(13)">
      <Real declaredType="AngularVelocity" min="0.0" max="1000.0" start="1.4660765716752366"/>
    </ScalarVariable>
    <!-- 43 -->
    <ScalarVariable name="k_t" valueReference="103" causality="parameter" variability="fixed"
      description="Viscous torsional damping: d(omega)/dt = -k_t*omega from damping alone">
      <Real unit="1/s" min="0.0" max="1000.0" start="0.1"/>
    </ScalarVariable>
    <!-- 44 -->
    <ScalarVariable name="normalForceModel" valueReference="104" causality="parameter" variability="fixed"
      description="Contact normal force from the survey: gravity (g*rho*A*sin(inc), no buoyancy) or softString (Johancsik, tension and curvature, buoyed by mudDensity)">
      <Enumeration declaredType="NormalForceModel" start="0"/>
    </ScalarVariable>
    <!-- 45 -->
    <ScalarVariable name="mudDensity" valueReference="105" causality="parameter" variability="fixed"
      description="Mud density for the buoyed weight (softString model only)">
      <Real unit="kg/m3" min="0.0" max="100000.0" start="1200.0"/>
    </ScalarVariable>
    <!-- 46 -->
    <ScalarVariable name="surveyFile" valueReference="106" causality="parameter" variability="fixed"
      description="Survey CSV (MD m, inclination deg, azimuth deg per line); a relative path is looked up in the resources folder first; empty = the built-in Well B survey">
      <String start=""/>
    </ScalarVariable>
    <!-- 47 -->
    <ScalarVariable name="nCells" valueReference="107" causality="parameter" variability="fixed"
      description="Requested number of grid steps along the string; the solver step is 0.01 s divided by an even integer chosen to match it (see nNodes, solverStep)">
      <Integer min="16" max="400000" start="1000"/>
    </ScalarVariable>
    <!-- 48 -->
    <ScalarVariable name="J_TD" valueReference="120" causality="parameter" variability="fixed"
      description="Top-drive inertia (the J_TD of eq. 8); the PI gains are not needed: the motor torque is measured">
      <Real unit="kg.m2" min="0.0" max="1000000000.0" start="2900.0"/>
    </ScalarVariable>
    <!-- 49 -->
    <ScalarVariable name="mu_s_0" valueReference="140" causality="parameter" variability="fixed"
      description="Initial estimate of the static friction factor (estimators/observer.py derives it from the record: 1.5*mu_k_0)">
      <Real min="0.0" max="10.0" start="0.3"/>
    </ScalarVariable>
    <!-- 50 -->
    <ScalarVariable name="mu_k_0" valueReference="141" causality="parameter" variability="fixed"
      description="Initial estimate of the kinetic friction factor (estimators/observer.py: mean motor torque over coulombScale)">
      <Real min="0.0" max="10.0" start="0.2"/>
    </ScalarVariable>
    <!-- 51 -->
    <ScalarVariable name="p_0" valueReference="150" causality="parameter" variability="fixed"
      description="Gain of the speed-error injection into the top-drive equation (8): omega_hat' = (tau_m - tau_hat)/J_TD - p_0*e">
      <Real unit="1/s" min="0.0" max="1000.0" start="1.0"/>
    </ScalarVariable>
    <!-- 52 -->
    <ScalarVariable name="P_0" valueReference="151" causality="parameter" variability="fixed"
      description="Injection of e into alpha(t,0): alpha(t,0) = 2*omega_hat - beta(t,0) - P_0*e (P_0 = 2 drives the string with the measured speed)">
      <Real min="0.0" max="10.0" start="0.0"/>
    </ScalarVariable>
    <!-- 53 -->
    <ScalarVariable name="p_alpha" valueReference="152" causality="parameter" variability="fixed"
      description="Distributed injection of e into alpha, eq. (9)">
      <Real unit="1/s" min="0.0" max="1000.0" start="0.0"/>
    </ScalarVariable>
    <!-- 54 -->
    <ScalarVariable name="p_beta" valueReference="153" causality="parameter" variability="fixed"
      description="Distributed injection of e into beta, eq. (10)">
      <Real unit="1/s" min="0.0" max="1000.0" start="0.0"/>
    </ScalarVariable>
    <!-- 55 -->
    <ScalarVariable name="P_1" valueReference="154" causality="parameter" variability="fixed"
      description="Injection of e into beta on the upper side of each section interface">
      <Real min="0.0" max="10.0" start="0.0"/>
    </ScalarVariable>
    <!-- 56 -->
    <ScalarVariable name="kappa" valueReference="155" causality="parameter" variability="fixed"
      description="Transparency gain of the top boundary: adds kappa*(nu_f/Z_1 - e_f) to alpha(t,0), nu_f the filtered torque innovation tau_m - tau_hat (1: errors leave through the top; 0 keeps the information on mu_s, docs/observer.md)">
      <Real min="0.0" max="10.0" start="0.0"/>
    </ScalarVariable>
    <!-- 57 -->
    <ScalarVariable name="nuFilterTimeConstant" valueReference="156" causality="parameter" variability="fixed"
      description="Time constant of the first-order filter on the torque innovation used by kappa">
      <Real unit="s" min="0.0" max="1000.0" start="0.05"/>
    </ScalarVariable>
    <!-- 58 -->
    <ScalarVariable name="eFilterTimeConstant" valueReference="157" causality="parameter" variability="fixed"
      description="Time constant of the first-order filter on e used by the adaptation laws">
      <Real unit="s" min="0.0" max="1000.0" start="1.0"/>
    </ScalarVariable>
    <!-- 59 -->
    <ScalarVariable name="l_k" valueReference="158" causality="parameter" variability="fixed"
      description="Rate of the kinetic law (13) while the whole string is kinematic: mu_k' = l_k*J_TD*p_0*e_f/coulombScale">
      <Real unit="1/s" min="0.0" max="1000.0" start="0.05"/>
    </ScalarVariable>
    <!-- 60 -->
    <ScalarVariable name="l_s" valueReference="159" causality="parameter" variability="fixed"
      description="Rate of the static law (12) while a node is in the band: mu_s' = l_s*clip(Newton step on mean e_f^2 of the twins at mu_s_hat +- delta_s); 0 freezes mu_s and does not run the twins">
      <Real unit="1/s" min="0.0" max="1000.0" start="0.02"/>
    </ScalarVariable>
    <!-- 61 -->
    <ScalarVariable name="delta_s" valueReference="160" causality="parameter" variability="fixed"
      description="Offset in mu_s of the two twin observers that measure the slope of the fit; also the largest Newton step">
      <Real min="0.0" max="1.0" start="0.02"/>
    </ScalarVariable>
    <!-- 62 -->
    <ScalarVariable name="costTimeConstant" valueReference="161" causality="parameter" variability="fixed"
      description="Time constant of the running mean of e_f^2 compared between the observer and its twins">
      <Real unit="s" min="0.0" max="1000000.0" start="60.0"/>
    </ScalarVariable>
    <!-- 63 -->
    <ScalarVariable name="adaptStart" valueReference="162" causality="parameter" variability="fixed"
      description="The static law (12) acts from this time on (the running means need history)">
      <Real unit="s" min="0.0" max="1000000.0" start="30.0"/>
    </ScalarVariable>
    <!-- 64 -->
    <ScalarVariable name="gateDelay" valueReference="163" causality="parameter" variability="fixed"
      description="The static law stays on this long after the string has left the band">
      <Real unit="s" min="0.0" max="1000.0" start="0.0"/>
    </ScalarVariable>
    <!-- 65 -->
    <ScalarVariable name="muMin" valueReference="164" causality="parameter" variability="fixed"
      description="Lower projection bound of both estimates">
      <Real min="0.0" max="10.0" start="0.01"/>
    </ScalarVariable>
    <!-- 66 -->
    <ScalarVariable name="muMax" valueReference="165" causality="parameter" variability="fixed"
      description="Upper projection bound of both estimates">
      <Real min="0.0" max="10.0" start="2.0"/>
    </ScalarVariable>
    <!-- 67 -->
    <ScalarVariable name="tau_m_meas" valueReference="200" causality="input" variability="continuous"
      description="Measured motor torque (held over each step)">
      <Real declaredType="Torque" min="-1000000000.0" max="1000000000.0" start="0.0"/>
    </ScalarVariable>
    <!-- 68 -->
    <ScalarVariable name="omega_td_meas" valueReference="201" causality="input" variability="continuous"
      description="Measured top-drive speed (held over each step)">
      <Real declaredType="AngularVelocity" min="-1000.0" max="1000.0" start="0.0"/>
    </ScalarVariable>
    <!-- 69 -->
    <ScalarVariable name="mu_s_hat" valueReference="300" causality="output" variability="continuous"
      description="Estimate of the static friction factor: the static law's (mu_s_law) until the start-up stage refines it (startup = refined), then the refined value">
      <Real/>
    </ScalarVariable>
    <!-- 70 -->
    <ScalarVariable name="mu_k_hat" valueReference="301" causality="output" variability="continuous"
      description="Estimate of the kinetic friction factor">
      <Real/>
    </ScalarVariable>
    <!-- 71 -->
    <ScalarVariable name="omega_bit_hat" valueReference="302" causality="output" variability="continuous"
      description="Estimated bit speed">
      <Real declaredType="AngularVelocity"/>
    </ScalarVariable>
    <!-- 72 -->
    <ScalarVariable name="tau_surface_hat" valueReference="303" causality="output" variability="continuous"
      description="Estimated surface torque tau(t,0) = Z_1*(omega_td_hat - beta_hat(t,0))">
      <Real declaredType="Torque"/>
    </ScalarVariable>
    <!-- 73 -->
    <ScalarVariable name="omega_td_hat" valueReference="304" causality="output" variability="continuous"
      description="Observer top-drive speed">
      <Real declaredType="AngularVelocity"/>
    </ScalarVariable>
    <!-- 74 -->
    <ScalarVariable name="e" valueReference="305" causality="output" variability="continuous"
      description="Speed error e = omega_td_hat - omega_td_meas of the last solver step">
      <Real declaredType="AngularVelocity"/>
    </ScalarVariable>
    <!-- 75 -->
    <ScalarVariable name="e_filt" valueReference="306" causality="output" variability="continuous"
      description="Speed error after the eFilterTimeConstant filter">
      <Real declaredType="AngularVelocity"/>
    </ScalarVariable>
    <!-- 76 -->
    <ScalarVariable name="min_omega_hat" valueReference="307" causality="output" variability="continuous"
      description="Signed minimum of the estimated speed over the string">
      <Real declaredType="AngularVelocity"/>
    </ScalarVariable>
    <!-- 77 -->
    <ScalarVariable name="stuck_fraction_hat" valueReference="308" causality="output" variability="continuous"
      description="Share of the string length with estimated |omega| &lt; omega_c">
      <Real/>
    </ScalarVariable>
    <!-- 78 -->
    <ScalarVariable name="gate" valueReference="309" causality="output" variability="continuous"
      description="Which law acted in the last step: 1 = kinetic law (13), whole string kinematic; 2 = static law (12), a node in the band">
      <Real/>
    </ScalarVariable>
    <!-- 79 -->
    <ScalarVariable name="cost" valueReference="310" causality="output" variability="continuous"
      description="Running mean of e_filt^2 (costTimeConstant)">
      <Real unit="rad2/s2"/>
    </ScalarVariable>
    <!-- 80 -->
    <ScalarVariable name="newtonStep" valueReference="311" causality="output" variability="continuous"
      description="Last Newton step of the static law before its clip to +-delta_s">
      <Real/>
    </ScalarVariable>
    <!-- 81 -->
    <ScalarVariable name="solverStep" valueReference="400" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Internal solver step dt (divides 0.01 s)">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- 82 -->
    <ScalarVariable name="nNodes" valueReference="401" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Grid nodes along the string (nodes = grid steps + 1)">
      <Integer/>
    </ScalarVariable>
    <!-- 83 -->
    <ScalarVariable name="stringLengthModel" valueReference="402" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="String length the waves see: each section rounded to whole grid steps of its own c*dt">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 84 -->
    <ScalarVariable name="travelTime" valueReference="403" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Wave travel time from top to bit on the grid">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- 85 -->
    <ScalarVariable name="coulombScale" valueReference="404" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Coulomb torque of the whole string per unit friction factor, sum of r_o*F_N*dx (the normalisation C of the laws)">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- 86 -->
    <ScalarVariable name="startupStage" valueReference="170" causality="parameter" variability="fixed"
      description="Run the start-up stage: refine mu_s_hat from the first breakaway of a run that starts at rest (docs/observer.md)">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 87 -->
    <ScalarVariable name="startupWindow" valueReference="171" causality="parameter" variability="fixed"
      description="Length of the fitted start-up from t = 0 (a whole multiple of 0.01 s)">
      <Real unit="s" min="0.01" max="1000.0" start="10.0"/>
    </ScalarVariable>
    <!-- 88 -->
    <ScalarVariable name="startupScanStart" valueReference="172" causality="parameter" variability="fixed"
      description="When the scan starts, with mu_k and the static law's mu_s taken as their means since half that time (a whole multiple of 0.01 s, at least startupWindow)">
      <Real unit="s" min="0.01" max="100000.0" start="80.0"/>
    </ScalarVariable>
    <!-- 89 -->
    <ScalarVariable name="startupScanDuration" valueReference="173" causality="parameter" variability="fixed"
      description="The scan's work is spread evenly over this much of the run (longer: less work per step)">
      <Real unit="s" min="0.01" max="100000.0" start="30.0"/>
    </ScalarVariable>
    <!-- 90 -->
    <ScalarVariable name="startupRatioMax" valueReference="174" causality="parameter" variability="fixed"
      description="The coarse scan of mu_s runs from mu_k to startupRatioMax*mu_k (and at most muMax)">
      <Real min="1.0" max="100.0" start="2.5"/>
    </ScalarVariable>
    <!-- 91 -->
    <ScalarVariable name="mu_s_law" valueReference="312" causality="output" variability="continuous"
      description="The static law's (12) estimate of the static friction factor">
      <Real/>
    </ScalarVariable>
    <!-- 92 -->
    <ScalarVariable name="startup" valueReference="313" causality="output" variability="discrete"
      description="State of the start-up stage">
      <Enumeration declaredType="StartupStatus"/>
    </ScalarVariable>
    <!-- 93 -->
    <ScalarVariable name="startupMuK" valueReference="314" causality="output" variability="discrete"
      description="The kinetic friction factor the scan's copies run at (mean of mu_k_hat since startupScanStart/2; 0 before the scan)">
      <Real/>
    </ScalarVariable>
    <!-- 94 -->
    <ScalarVariable name="startupMuSFit" valueReference="315" causality="output" variability="discrete"
      description="The mu_s whose copy fits the start-up best (midpoint of the best plateau; 0 until the scan ends)">
      <Real/>
    </ScalarVariable>
    <!-- 95 -->
    <ScalarVariable name="startupWeight" valueReference="316" causality="output" variability="discrete"
      description="Weight of startupMuSFit against the static law's mu_s in mu_s_hat: SNR factor times fit factor, in [0, 1]">
      <Real/>
    </ScalarVariable>
    <!-- 96 -->
    <ScalarVariable name="startupSnr" valueReference="317" causality="output" variability="discrete"
      description="Signal-to-noise ratio of the inputs until startupScanStart, the lower of the two (300 dB for noise-free inputs; 0 before the scan)">
      <Real unit="dB"/>
    </ScalarVariable>
    <!-- 97 -->
    <ScalarVariable name="twinCellFraction" valueReference="166" causality="parameter" variability="fixed"
      description="Grid of the twins of the static law (12): their cells over nCells (at least 16 cells). 1 runs two twins on the observer's own grid; below 1, three (at mu_s_hat and +- delta_s) on the coarser grid, at about that fraction squared of the cost each (docs/observer.md, Twin grid)">
      <Real min="0.0" max="1.0" start="1.0"/>
    </ScalarVariable>
    <!-- 98 -->
    <ScalarVariable name="estimateStatus" valueReference="318" causality="output" variability="discrete"
      description="Whether the estimates (mu_s_hat, mu_k_hat, mu_s_law and the start-up stage's) are within the range they were calibrated for: the first departure stays for the rest of the run and is logged once as a warning naming the step and the range">
      <Enumeration declaredType="EstimateStatus"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="69" dependencies=""/>
      <Unknown index="70" dependencies=""/>
      <Unknown index="71" dependencies=""/>
      <Unknown index="72" dependencies=""/>
      <Unknown index="73" dependencies=""/>
      <Unknown index="74" dependencies=""/>
      <Unknown index="75" dependencies=""/>
      <Unknown index="76" dependencies=""/>
      <Unknown index="77" dependencies=""/>
      <Unknown index="78" dependencies=""/>
      <Unknown index="79" dependencies=""/>
      <Unknown index="80" dependencies=""/>
      <Unknown index="91" dependencies=""/>
      <Unknown index="92" dependencies=""/>
      <Unknown index="93" dependencies=""/>
      <Unknown index="94" dependencies=""/>
      <Unknown index="95" dependencies=""/>
      <Unknown index="96" dependencies=""/>
      <Unknown index="98" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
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
      <Unknown index="80"/>
      <Unknown index="81"/>
      <Unknown index="82"/>
      <Unknown index="83"/>
      <Unknown index="84"/>
      <Unknown index="85"/>
      <Unknown index="91"/>
      <Unknown index="92"/>
      <Unknown index="93"/>
      <Unknown index="94"/>
      <Unknown index="95"/>
      <Unknown index="96"/>
      <Unknown index="98"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
