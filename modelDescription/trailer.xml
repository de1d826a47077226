<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="PoweredTrailer.Trailer" guid="{2f03ae9d-055a-5ec2-8d36-d8255e92f336}" description="Three-wheel trailer with a single steered and driven front wheel (3 DOF + pose): load transfer onto the drive wheel, traction limit, drawbar steering, rotating drive inertia (spec §2)" generationTool="powered-trailer 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="trailer" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
      <DisplayUnit name="km/h" factor="3.6"/>
      <DisplayUnit name="mph" factor="2.2369362920544025"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="m2">
      <BaseUnit m="2"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg/m3">
      <BaseUnit kg="1" m="-3"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="rpm" factor="9.54929658551372"/>
      <DisplayUnit name="deg/s" factor="57.29577951308232"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="N/rad">
      <BaseUnit kg="1" m="1" s="-2" rad="-1"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Angle" description="Plane angle, computed in rad, shown in deg">
      <Real quantity="Angle" unit="rad" displayUnit="deg"/>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Life-cycle events: initialisation, termination, reset, FMU-state restore"/>
    <Category name="logStatusWarning" description="Calls that succeed with fmi2Warning"/>
    <Category name="logStatusDiscard" description="Steps refused with fmi2Discard (always logged)"/>
    <Category name="logStatusError" description="Calls refused with fmi2Error (always logged)"/>
    <Category name="logStatusFatal" description="Internal faults reported with fmi2Fatal (always logged)"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="tau_wheel" valueReference="0" description="Drive torque at the front wheel" causality="input" variability="continuous">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="F_hitch_x" valueReference="1" description="Hitch force on the trailer at its coupler, ground X" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="F_hitch_y" valueReference="2" description="Hitch force on the trailer at its coupler, ground Y" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="delta_t" valueReference="3" description="Front-wheel angle relative to the trailer body (set by the drawbar) (shown in deg; plausible [-1, 1] rad)" causality="input" variability="continuous">
      <Real declaredType="Angle" unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="x" valueReference="4" description="CG position, ground X" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="5" description="CG position, ground Y" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="psi" valueReference="6" description="Heading (yaw angle) (shown in deg)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Angle" unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="vx" valueReference="7" description="Body-frame longitudinal speed u (shown in km/h)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <ScalarVariable name="vy" valueReference="8" description="Body-frame lateral speed v (shown in km/h)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <ScalarVariable name="r" valueReference="9" description="Yaw rate (shown in deg/s)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="tongue_x" valueReference="10" description="Coupler position, ground X" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="tongue_y" valueReference="11" description="Coupler position, ground Y" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="tongue_vx" valueReference="12" description="Coupler velocity, ground X (shown in km/h)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <ScalarVariable name="tongue_vy" valueReference="13" description="Coupler velocity, ground Y (shown in km/h)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <ScalarVariable name="omega_wheel" valueReference="14" description="Drive-wheel angular speed (rolling without slip) (shown in rpm)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <ScalarVariable name="F_drive" valueReference="15" description="Drive force along the wheel after the traction limit" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="W_front" valueReference="16" description="Normal load on the drive wheel" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="F_drive_max" valueReference="17" description="Traction limit of the drive wheel when driving" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="ax" valueReference="18" description="Body-frame longitudinal acceleration du/dt" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="m" valueReference="19" description="Mass (paper: loaded 1500, unloaded 1000) (plausible [100, 3000] kg)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="1" start="1500"/>
    </ScalarVariable>
    <ScalarVariable name="Iz" valueReference="20" description="Yaw moment of inertia (plausible [100, 6000] kg.m2)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="1" start="1580"/>
    </ScalarVariable>
    <ScalarVariable name="a" valueReference="23" description="CG to front (drive) wheel (plausible [0.3, 3] m)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" start="1.524"/>
    </ScalarVariable>
    <ScalarVariable name="b" valueReference="24" description="CG to rear axle (plausible [0.3, 3] m)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" start="1.524"/>
    </ScalarVariable>
    <ScalarVariable name="f" valueReference="25" description="Front wheel centre to coupler (plausible [0, 1] m)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" start="0.1905"/>
    </ScalarVariable>
    <ScalarVariable name="h" valueReference="26" description="CG height (plausible [0.1, 1.5] m)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" start="0.36"/>
    </ScalarVariable>
    <ScalarVariable name="r_w" valueReference="27" description="Drive-wheel radius (plausible [0.1, 0.5] m)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.01" start="0.1905"/>
    </ScalarVariable>
    <ScalarVariable name="C_f" valueReference="28" description="Front-wheel cornering stiffness (plausible [5000, 200000] N/rad)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/rad" min="0" start="60000"/>
    </ScalarVariable>
    <ScalarVariable name="C_r" valueReference="29" description="Rear-axle cornering stiffness (plausible [5000, 200000] N/rad)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/rad" min="0" start="60000"/>
    </ScalarVariable>
    <ScalarVariable name="mu" valueReference="30" description="Tyre-road friction coefficient (plausible [0.1, 1.2])" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0" max="3" start="0.9"/>
    </ScalarVariable>
    <ScalarVariable name="Crr" valueReference="31" description="Rolling-resistance coefficient (plausible [0.005, 0.05])" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0" start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="Cd" valueReference="32" description="Drag coefficient (plausible [0.1, 1.5])" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="A" valueReference="33" description="Frontal area (plausible [0.2, 5] m2)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m2" min="0" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="rho" valueReference="34" description="Air density (plausible [0.9, 1.4] kg/m3)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg/m3" min="0" start="1.2"/>
    </ScalarVariable>
    <ScalarVariable name="J_drive" valueReference="35" description="Inertia of wheel, gear and rotor referred to the wheel (plausible [0, 10] kg.m2)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0" start="1.3"/>
    </ScalarVariable>
    <ScalarVariable name="u_min" valueReference="36" description="Slip-angle regularisation speed (and lateral-force fade) (shown in km/h; plausible [0.5, 5] m/s)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" displayUnit="km/h" min="0.01" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="grade" valueReference="37" description="Road grade, uphill positive (shown in deg; plausible [-0.3, 0.3] rad)" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Angle" unit="rad" min="-1.5" max="1.5" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="x0" valueReference="38" description="Initial CG position, ground X" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y0" valueReference="39" description="Initial CG position, ground Y" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="psi0" valueReference="40" description="Initial heading (shown in deg)" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Angle" unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="v0" valueReference="41" description="Initial longitudinal speed (shown in km/h; plausible [0, 45] m/s)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" displayUnit="km/h" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="h_int" valueReference="42" description="Internal RK4 step (the communication step is split into equal sub-steps of at most h_int) (plausible [0.00001, 0.002] s)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0.000001" max="0.01" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="F_brake_cmd" valueReference="43" description="Service-brake demand (from the hitch controller, spec §8.3; negative counts as 0)" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="F_brake_max" valueReference="44" description="Largest service-brake force on the rear wheels (spec §8.3) (plausible [0, 20000] N)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" min="0" start="6000"/>
    </ScalarVariable>
    <ScalarVariable name="F_brake" valueReference="45" description="Service-brake force on the trailer along its x axis (opposes motion, holds at rest)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies="4" dependenciesKind="dependent"/>
      <Unknown index="16" dependencies="1" dependenciesKind="dependent"/>
      <Unknown index="17" dependencies="1" dependenciesKind="dependent"/>
      <Unknown index="18" dependencies=""/>
      <Unknown index="19" dependencies="1 2 3 4 42" dependenciesKind="dependent dependent dependent dependent dependent"/>
      <Unknown index="44" dependencies="1 2 3 4 42" dependenciesKind="dependent dependent dependent dependent dependent"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5" dependencies="37" dependenciesKind="dependent"/>
      <Unknown index="6" dependencies="38" dependenciesKind="dependent"/>
      <Unknown index="7" dependencies="39" dependenciesKind="dependent"/>
      <Unknown index="8" dependencies="40" dependenciesKind="dependent"/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies="22 24 37 39" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="12" dependencies="22 24 38 39" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="13" dependencies="39 40" dependenciesKind="dependent dependent"/>
      <Unknown index="14" dependencies="39 40" dependenciesKind="dependent dependent"/>
      <Unknown index="15" dependencies="4 26 40" dependenciesKind="dependent dependent dependent"/>
      <Unknown index="16" dependencies="1 20 22 23 25 26 29 30 36 40" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="17" dependencies="1 20 22 23 25 26 29 30 36 40" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="18" dependencies="20 22 23 25 29 30 36 40" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="19" dependencies="1 2 3 4 20 22 23 25 26 27 29 30 31 32 33 34 35 36 39 40 42 43" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="44" dependencies="1 2 3 4 20 22 23 25 26 27 29 30 31 32 33 34 35 36 39 40 42 43" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
