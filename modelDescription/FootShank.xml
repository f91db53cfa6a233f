<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="FootShank"
  guid="{9c4e2b7a-61f0-4b3d-8d25-3f7a1e6c0b42}"
  description="One-degree-of-freedom foot-shank model of Stalbom (2008, KTH), section 5.1 and Appendix 1: foot and shank of both legs, thigh and HAT as a point mass at the knee, toe on the ground, knee held above the toe (Eq. 21), equation of motion from the Lagrangian (Eq. 22)."
  author="dropjump-fmu contributors"
  version="0.1.0"
  license="MIT"
  generationTool="dropjump-fmu"
  variableNamingConvention="structured"
  numberOfEventIndicators="2">

  <ModelExchange
    modelIdentifier="FootShank"
    completedIntegratorStepNotNeeded="true"
    canGetAndSetFMUstate="true"
    providesDirectionalDerivative="true"
    canSerializeFMUstate="true"
    canNotUseMemoryManagementFunctions="true"/>

  <CoSimulation
    modelIdentifier="FootShank"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="true"
    maxOutputDerivativeOrder="1"
    canGetAndSetFMUstate="true"
    providesDirectionalDerivative="true"
    canSerializeFMUstate="true"
    canNotUseMemoryManagementFunctions="true"/>

  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/><DisplayUnit name="mm" factor="1000"/><DisplayUnit name="cm" factor="100"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="J"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/><DisplayUnit name="deg" factor="57.29577951308232"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/><DisplayUnit name="deg/s" factor="57.29577951308232"/></Unit>
    <Unit name="rad/s2"><BaseUnit rad="1" s="-2"/><DisplayUnit name="deg/s2" factor="57.29577951308232"/></Unit>
    <Unit name="1"><BaseUnit/></Unit>
  </UnitDefinitions>

  <TypeDefinitions>
    <SimpleType name="TorqueModel" description="How the muscle force enters the equation of motion">
      <Enumeration>
        <Item name="thesis" value="1" description="Appendix 1: potential 2 Moment theta2, Q = -n_legs F_MT r_MT dtheta2/dtheta1 (produced the published results)"/>
        <Item name="virtualWork" value="2" description="Q = -n_legs F_MT dl_MT/dtheta1, the virtual work along the muscle path"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Initialization and state changes"/>
    <Category name="logStatusWarning" description="Calls that return Warning"/>
    <Category name="logStatusDiscard" description="Calls that return Discard: a step that would carry the leg past the reach of the knee constraint; with contactEvents, heel contact (lift-off ends the simulation: FMI 2.0 Discard with fmi2Terminated, FMI 3.0 OK with terminateSimulation)"/>
    <Category name="logStatusError" description="Calls that return Error: the refused value and why"/>
    <Category name="logStatusFatal" description="Calls that return Fatal"/>
    <Category name="logAll" description="Every call"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="0.22" stepSize="1e-4" tolerance="1e-8"/>

  <VendorAnnotations>
    <Tool name="dropjump-fmu">
      <!-- One element (the schema allows one per tool):
           eventIndicators: the variables that are Model Exchange's event indicators, z0 = GRF
             (lift-off: the ground reaction falls to zero), z1 = footAngle (heel contact); they
             act with contactEvents only.
           fmi3InputDerivatives: FMI 3.0 has no fmi3SetRealInputDerivatives; the derivative of an
             input is an input of its own whose derivative attribute names it. Pairs D:I, the
             value reference D of der(input I) in the FMI 3.0 description; FMI 2.0 masters use
             fmi2SetRealInputDerivatives.
           exclusiveMin, exclusiveMax: the variables whose min (max) is itself refused, an open
             bound (FMI's min and max are closed): m_foot > 0, 0 < tolerance < 1. -->
      <Interface eventIndicators="11 8" fmi3InputDerivatives="39:1"
        exclusiveMin="m_foot l_foot m_shank l_shank path_shank_fraction path_foot_factor tolerance"
        exclusiveMax="tolerance"/>
    </Tool>
  </VendorAnnotations>

  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous" description="Simulation time">
      <Real unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="F_MT" valueReference="1" causality="input" variability="continuous" description="Soleus force in each leg (input; its first derivative is used inside a step)">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="l_MT" valueReference="2" causality="output" variability="continuous" initial="calculated" description="Soleus musculotendon length along the Appendix path">
      <Real unit="m" displayUnit="mm"/>
    </ScalarVariable>
    <ScalarVariable name="v_MT" valueReference="3" causality="output" variability="continuous" initial="calculated" description="d l_MT / dt">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="theta1" valueReference="4" causality="output" variability="continuous" initial="calculated" description="Absolute foot angle theta1 (toe-ankle line against the ground)">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="omega1" valueReference="5" causality="output" variability="continuous" initial="calculated" description="d theta1 / dt">
      <Real unit="rad/s" displayUnit="deg/s" derivative="5"/>
    </ScalarVariable>
    <ScalarVariable name="der(omega1)" valueReference="6" causality="local" variability="continuous" initial="calculated" description="d omega1 / dt from the Lagrangian equation of motion (Eq. 22)">
      <Real unit="rad/s2" derivative="6"/>
    </ScalarVariable>
    <ScalarVariable name="theta2" valueReference="7" causality="output" variability="continuous" initial="calculated" description="Absolute shank angle, acos(-l1/l2 cos theta1) (Eq. 21)">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="footAngle" valueReference="8" causality="output" variability="continuous" initial="calculated" description="Angle between ground and sole, theta1 - 34 deg (Eq. 19)">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="ankleAngle" valueReference="9" causality="output" variability="continuous" initial="calculated" description="Angle between shank and sole, zero when perpendicular (Eq. 20)">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="r_MT" valueReference="10" causality="output" variability="continuous" initial="calculated" description="Soleus moment arm (Eq. 23, Appendix coefficients)">
      <Real unit="m" displayUnit="cm"/>
    </ScalarVariable>
    <ScalarVariable name="GRF" valueReference="11" causality="output" variability="continuous" initial="calculated" description="Vertical ground reaction at the toes, from the accelerations of foot, shank and knee mass: at the end of the last step (co-simulation), at the force as set (model exchange)">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="kneeHeight" valueReference="12" causality="output" variability="continuous" initial="calculated" description="Height of the knee above the ground">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="m_foot" valueReference="13" causality="parameter" variability="fixed" initial="exact" description="Mass of both feet (Table 3); must be positive">
      <Real unit="kg" start="2.2" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="lc_foot" valueReference="14" causality="parameter" variability="fixed" initial="exact" description="Toe to foot centre of mass (Table 3)">
      <Real unit="m" start="0.095" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="l_foot" valueReference="15" causality="parameter" variability="fixed" initial="exact" description="Toe to ankle, l1 (Table 3); must be positive">
      <Real unit="m" start="0.175" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="J_foot" valueReference="16" causality="parameter" variability="fixed" initial="exact" description="Moment of inertia of both feet about their centre of mass (Table 3)">
      <Real unit="kg.m2" start="0.008" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="m_shank" valueReference="17" causality="parameter" variability="fixed" initial="exact" description="Mass of both shanks (Table 3); must be positive">
      <Real unit="kg" start="7.5" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="lc_shank" valueReference="18" causality="parameter" variability="fixed" initial="exact" description="Ankle to shank centre of mass (Table 3)">
      <Real unit="m" start="0.274" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="l_shank" valueReference="19" causality="parameter" variability="fixed" initial="exact" description="Ankle to knee, l2 (Table 3); must be positive">
      <Real unit="m" start="0.435" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="J_shank" valueReference="20" causality="parameter" variability="fixed" initial="exact" description="Moment of inertia of both shanks about their centre of mass (Table 3)">
      <Real unit="kg.m2" start="0.065" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="m_thigh" valueReference="21" causality="parameter" variability="fixed" initial="exact" description="Mass of both thighs, a point mass at the knee (Table 3)">
      <Real unit="kg" start="15.15" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="m_HAT" valueReference="22" causality="parameter" variability="fixed" initial="exact" description="Mass of head, arms and trunk, a point mass at the knee (Table 3)">
      <Real unit="kg" start="51.22" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="23" causality="parameter" variability="fixed" initial="exact" description="Gravitational acceleration">
      <Real unit="m/s2" start="9.81" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="path_shank_fraction" valueReference="24" causality="parameter" variability="fixed" initial="exact" description="Soleus origin on the shank, as a fraction of l2 above the ankle (Appendix LMTL); must be positive">
      <Real unit="1" start="0.65" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="path_angle" valueReference="25" causality="parameter" variability="fixed" initial="exact" description="Heel insertion angle below the toe-ankle line (Appendix CMTA = pi/18)">
      <Real unit="rad" displayUnit="deg" start="0.17453292519943295"/>
    </ScalarVariable>
    <ScalarVariable name="path_foot_factor" valueReference="26" causality="parameter" variability="fixed" initial="exact" description="Heel insertion distance from the toe, as a multiple of l1 (Appendix FMTF); must be positive">
      <Real unit="1" start="1.07" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="theta1_start" valueReference="27" causality="parameter" variability="fixed" initial="exact" description="theta1 at ground contact (Appendix: 54 deg)">
      <Real unit="rad" displayUnit="deg" start="0.9424777960769379"/>
    </ScalarVariable>
    <ScalarVariable name="v_knee_start" valueReference="28" causality="parameter" variability="fixed" initial="exact" description="Downward knee speed at ground contact (Appendix StartV = 0.27 sqrt(9.81))">
      <Real unit="m/s" start="0.8456648272217546" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="torqueModel" valueReference="29" causality="parameter" variability="fixed" initial="exact" description="How the muscle force enters the equation of motion">
      <Enumeration declaredType="TorqueModel" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="n_legs" valueReference="30" causality="parameter" variability="fixed" initial="exact" description="Number of legs, each with one soleus carrying F_MT">
      <Integer start="2" min="1"/>
    </ScalarVariable>
    <ScalarVariable name="tolerance" valueReference="31" causality="parameter" variability="fixed" initial="exact" description="Relative and absolute error tolerance of the integration inside each step, in (0, 1)">
      <Real unit="1" start="1e-8" min="0" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="E_kin" valueReference="32" causality="output" variability="continuous" initial="calculated" description="Kinetic energy of feet, shanks and the thigh-HAT point mass at the knee (Table 3 masses, both legs): 1/2 M(theta1) omega1^2 of the Lagrangian (Eq. 22)">
      <Real unit="J"/>
    </ScalarVariable>
    <ScalarVariable name="E_pot" valueReference="33" causality="output" variability="continuous" initial="calculated" description="Gravitational potential energy of the same masses above the ground (the toe's height), with g">
      <Real unit="J"/>
    </ScalarVariable>
    <ScalarVariable name="contactEvents" valueReference="34" causality="parameter" variability="fixed" initial="exact" description="true: the contact phase ends at lift-off (GRF reaching 0: liftOff; the simulation ends there) and heel contact (footAngle reaching 0) is refused with Discard, both located inside the step (co-simulation) or as state events (model exchange); false (default, the thesis): neither is checked">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="liftOff" valueReference="35" causality="output" variability="discrete" initial="calculated" description="true once GRF has reached 0 (contactEvents only): the toes leave the ground, the contact phase is over and the outputs hold the take-off state">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="v_takeoff" valueReference="36" causality="output" variability="discrete" initial="calculated" description="Vertical velocity of the knee point mass at lift-off, upward positive (0 before lift-off)">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="v_takeoff_com" valueReference="37" causality="output" variability="discrete" initial="calculated" description="Vertical velocity of the centre of mass of all segments at lift-off, upward positive (0 before lift-off)">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="rebound_height" valueReference="38" causality="output" variability="discrete" initial="calculated" description="Rise of the centre of mass after lift-off, max(v_takeoff_com, 0)^2 / (2 g): exact, since in flight only gravity acts vertically (0 before lift-off)">
      <Real unit="m" displayUnit="cm"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="5" dependenciesKind="dependent"/>
      <Unknown index="4" dependencies="5 6" dependenciesKind="dependent dependent"/>
      <Unknown index="5" dependencies="5" dependenciesKind="dependent"/>
      <Unknown index="6" dependencies="6" dependenciesKind="dependent"/>
      <Unknown index="8" dependencies="5" dependenciesKind="dependent"/>
      <Unknown index="9" dependencies="5" dependenciesKind="dependent"/>
      <Unknown index="10" dependencies="5" dependenciesKind="dependent"/>
      <Unknown index="11" dependencies="5" dependenciesKind="dependent"/>
      <Unknown index="12" dependencies="2 5 6" dependenciesKind="dependent dependent dependent"/>
      <Unknown index="13" dependencies="5" dependenciesKind="dependent"/>
      <Unknown index="33" dependencies="5 6" dependenciesKind="dependent dependent"/>
      <Unknown index="34" dependencies="5" dependenciesKind="dependent"/>
      <Unknown index="36" dependencies="" dependenciesKind=""/>
      <Unknown index="37" dependencies="" dependenciesKind=""/>
      <Unknown index="38" dependencies="" dependenciesKind=""/>
      <Unknown index="39" dependencies="" dependenciesKind=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="6" dependencies="6" dependenciesKind="dependent"/>
      <Unknown index="7" dependencies="2 5 6" dependenciesKind="dependent dependent dependent"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3" dependencies="16 20 25 26 27 28" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="4" dependencies="16 20 25 26 27 28 29" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="5" dependencies="28" dependenciesKind="dependent"/>
      <Unknown index="6" dependencies="16 20 28 29" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="7" dependencies="2 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="8" dependencies="16 20 28" dependenciesKind="dependent dependent dependent"/>
      <Unknown index="9" dependencies="28" dependenciesKind="dependent"/>
      <Unknown index="10" dependencies="16 20 28" dependenciesKind="dependent dependent dependent"/>
      <Unknown index="11" dependencies="16 20 28" dependenciesKind="dependent dependent dependent"/>
      <Unknown index="12" dependencies="2 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="13" dependencies="16 20 28" dependenciesKind="dependent dependent dependent"/>
      <Unknown index="33" dependencies="14 15 16 17 18 19 20 21 22 23 28 29" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="34" dependencies="14 15 16 18 19 20 22 23 24 28" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="36" dependencies="" dependenciesKind=""/>
      <Unknown index="37" dependencies="" dependenciesKind=""/>
      <Unknown index="38" dependencies="" dependenciesKind=""/>
      <Unknown index="39" dependencies="" dependenciesKind=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
