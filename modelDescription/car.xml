<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="PoweredTrailer.Car" guid="{57217468-2236-5725-9307-1f1f19e337f4}" description="Small car towing the trailer: linear bicycle model (3 DOF + pose) with a limited driver/powertrain speed loop and the hitch force at its ball (spec §1)" generationTool="powered-trailer 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="car" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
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
    <Unit name="N/m">
      <BaseUnit kg="1" s="-2"/>
    </Unit>
    <Unit name="N.s/m">
      <BaseUnit kg="1" s="-1"/>
    </Unit>
    <Unit name="N/rad">
      <BaseUnit kg="1" m="1" s="-2" rad="-1"/>
    </Unit>
    <Unit name="W">
      <BaseUnit kg="1" m="2" s="-3"/>
      <DisplayUnit name="kW" factor="0.001"/>
      <DisplayUnit name="hp" factor="0.0013410220895950279"/>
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
    <ScalarVariable name="delta" valueReference="0" description="Front road-wheel steering angle (shown in deg; plausible [-0.6, 0.6] rad)" causality="input" variability="continuous">
      <Real declaredType="Angle" unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="v_ref" valueReference="1" description="Speed demand to the driver (shown in km/h; plausible [0, 45] m/s)" causality="input" variability="continuous">
      <Real unit="m/s" displayUnit="km/h" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="F_hitch_x" valueReference="2" description="Hitch force on the car at its ball, ground X" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="F_hitch_y" valueReference="3" description="Hitch force on the car at its ball, ground Y" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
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
    <ScalarVariable name="hitch_x" valueReference="10" description="Hitch ball position, ground X" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="hitch_y" valueReference="11" description="Hitch ball position, ground Y" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="hitch_vx" valueReference="12" description="Hitch ball velocity, ground X (shown in km/h)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <ScalarVariable name="hitch_vy" valueReference="13" description="Hitch ball velocity, ground Y (shown in km/h)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <ScalarVariable name="speed" valueReference="14" description="Speed over ground sqrt(u^2 + v^2) (shown in km/h)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" displayUnit="km/h"/>
    </ScalarVariable>
    <ScalarVariable name="F_trac" valueReference="15" description="Traction (or braking) force of the driver/powertrain" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="ax" valueReference="16" description="Body-frame longitudinal acceleration du/dt" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="m" valueReference="17" description="Mass (plausible [500, 3000] kg)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="1" start="1200"/>
    </ScalarVariable>
    <ScalarVariable name="Iz" valueReference="18" description="Yaw moment of inertia (plausible [300, 6000] kg.m2)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="1" start="1800"/>
    </ScalarVariable>
    <ScalarVariable name="a1" valueReference="19" description="CG to front axle (plausible [0.5, 2.5] m)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="a2" valueReference="20" description="CG to rear axle (plausible [0.5, 2.5] m)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" start="1.5"/>
    </ScalarVariable>
    <ScalarVariable name="C_af" valueReference="21" description="Front-axle cornering stiffness (plausible [10000, 200000] N/rad)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/rad" min="0" start="80000"/>
    </ScalarVariable>
    <ScalarVariable name="C_ar" valueReference="22" description="Rear-axle cornering stiffness (plausible [10000, 200000] N/rad)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/rad" min="0" start="80000"/>
    </ScalarVariable>
    <ScalarVariable name="c_h" valueReference="23" description="CG to hitch ball (behind) (plausible [0.5, 4] m)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" start="2.5"/>
    </ScalarVariable>
    <ScalarVariable name="F_trac_max" valueReference="24" description="Largest traction force (plausible [500, 20000] N)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" min="0" start="3700"/>
    </ScalarVariable>
    <ScalarVariable name="P_max" valueReference="25" description="Largest traction power (shown in kW; plausible [10000, 300000] W)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="W" displayUnit="kW" min="0" start="70000"/>
    </ScalarVariable>
    <ScalarVariable name="F_brake_max" valueReference="26" description="Largest braking force (plausible [1000, 30000] N)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" min="0" start="9000"/>
    </ScalarVariable>
    <ScalarVariable name="Crr" valueReference="27" description="Rolling-resistance coefficient (plausible [0.005, 0.05])" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0" start="0.012"/>
    </ScalarVariable>
    <ScalarVariable name="CdA" valueReference="28" description="Drag area (plausible [0.3, 1.5] m2)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m2" min="0" start="0.7"/>
    </ScalarVariable>
    <ScalarVariable name="rho" valueReference="29" description="Air density (plausible [0.9, 1.4] kg/m3)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg/m3" min="0" start="1.2"/>
    </ScalarVariable>
    <ScalarVariable name="kp_drv" valueReference="30" description="Driver speed loop, proportional gain" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" min="0" start="3000"/>
    </ScalarVariable>
    <ScalarVariable name="ki_drv" valueReference="31" description="Driver speed loop, integral gain" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" min="0" start="1500"/>
    </ScalarVariable>
    <ScalarVariable name="u_min" valueReference="32" description="Slip-angle regularisation speed (and lateral-force fade) (shown in km/h; plausible [0.5, 5] m/s)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" displayUnit="km/h" min="0.01" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="grade" valueReference="33" description="Road grade, uphill positive (shown in deg; plausible [-0.3, 0.3] rad)" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Angle" unit="rad" min="-1.5" max="1.5" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="F_trac0" valueReference="34" description="Driver trim force (the steady road load for a trimmed start)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="x0" valueReference="35" description="Initial CG position, ground X" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y0" valueReference="36" description="Initial CG position, ground Y" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="psi0" valueReference="37" description="Initial heading (shown in deg)" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Angle" unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="v0" valueReference="38" description="Initial longitudinal speed (shown in km/h; plausible [0, 45] m/s)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" displayUnit="km/h" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="h_int" valueReference="39" description="Internal RK4 step (the communication step is split into equal sub-steps of at most h_int) (plausible [0.00001, 0.002] s)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0.000001" max="0.01" start="0.001"/>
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
      <Unknown index="15" dependencies=""/>
      <Unknown index="16" dependencies="2 3 4" dependenciesKind="dependent dependent dependent"/>
      <Unknown index="17" dependencies="2 3 4" dependenciesKind="dependent dependent dependent"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5" dependencies="36" dependenciesKind="dependent"/>
      <Unknown index="6" dependencies="37" dependenciesKind="dependent"/>
      <Unknown index="7" dependencies="38" dependenciesKind="dependent"/>
      <Unknown index="8" dependencies="39" dependenciesKind="dependent"/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies="24 36 38" dependenciesKind="dependent dependent dependent"/>
      <Unknown index="12" dependencies="24 37 38" dependenciesKind="dependent dependent dependent"/>
      <Unknown index="13" dependencies="38 39" dependenciesKind="dependent dependent"/>
      <Unknown index="14" dependencies="38 39" dependenciesKind="dependent dependent"/>
      <Unknown index="15" dependencies="39" dependenciesKind="dependent"/>
      <Unknown index="16" dependencies="2 3 4 18 25 26 27 28 29 30 31 34 35 38 39" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="17" dependencies="2 3 4 18 25 26 27 28 29 30 31 34 35 38 39" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
