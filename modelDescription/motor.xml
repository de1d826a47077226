<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="PoweredTrailer.DriveMotor" guid="{18e205ee-36b9-5b05-b0f1-703a98381eb1}" description="DC drive motor of the powered trailer: current-controlled two-quadrant chopper, reduction gear to the trailer's front wheel, battery energy and SOC (spec §3)" generationTool="powered-trailer 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="motor" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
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
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="W">
      <BaseUnit kg="1" m="2" s="-3"/>
      <DisplayUnit name="kW" factor="0.001"/>
      <DisplayUnit name="hp" factor="0.0013410220895950279"/>
    </Unit>
    <Unit name="J">
      <BaseUnit kg="1" m="2" s="-2"/>
      <DisplayUnit name="kWh" factor="0.00000027777777777777776"/>
    </Unit>
    <Unit name="V">
      <BaseUnit kg="1" m="2" s="-3" A="-1"/>
    </Unit>
    <Unit name="A">
      <BaseUnit A="1"/>
    </Unit>
    <Unit name="Ohm">
      <BaseUnit kg="1" m="2" s="-3" A="-2"/>
    </Unit>
    <Unit name="H">
      <BaseUnit kg="1" m="2" s="-2" A="-2"/>
    </Unit>
    <Unit name="V.s/rad">
      <BaseUnit kg="1" m="2" s="-2" A="-1" rad="-1"/>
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
    <ScalarVariable name="tau_cmd" valueReference="0" description="Wheel-torque demand from the controller" causality="input" variability="continuous">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="omega_wheel" valueReference="1" description="Angular speed of the driven wheel (shown in rpm)" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="rpm" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="tau_wheel" valueReference="2" description="Torque the drive applies to the wheel" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="tau_available" valueReference="3" description="Largest driving wheel torque available now (current, power, voltage limits)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="tau_regen_available" valueReference="4" description="Largest braking (regenerating) wheel torque available now, as a magnitude" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="i" valueReference="5" description="Armature current at the end of the last step" causality="output" variability="continuous" initial="calculated">
      <Real unit="A"/>
    </ScalarVariable>
    <ScalarVariable name="u_a" valueReference="6" description="Armature voltage set by the chopper" causality="output" variability="continuous" initial="calculated">
      <Real unit="V"/>
    </ScalarVariable>
    <ScalarVariable name="omega_motor" valueReference="7" description="Motor shaft speed N·omega_wheel (0 while declutched) (shown in rpm)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="rpm"/>
    </ScalarVariable>
    <ScalarVariable name="P_elec" valueReference="8" description="Electrical power drawn from the battery u_a·i (shown in kW)" causality="output" variability="continuous" initial="calculated">
      <Real unit="W" displayUnit="kW"/>
    </ScalarVariable>
    <ScalarVariable name="P_mech" valueReference="9" description="Mechanical power at the motor shaft tau_m·omega_m (shown in kW)" causality="output" variability="continuous" initial="calculated">
      <Real unit="W" displayUnit="kW"/>
    </ScalarVariable>
    <ScalarVariable name="P_wheel" valueReference="10" description="Power delivered to the wheel tau_wheel·omega_wheel (shown in kW)" causality="output" variability="continuous" initial="calculated">
      <Real unit="W" displayUnit="kW"/>
    </ScalarVariable>
    <ScalarVariable name="E_elec" valueReference="11" description="Electrical energy drawn since the start (shown in kWh)" causality="output" variability="continuous" initial="calculated">
      <Real unit="J" displayUnit="kWh"/>
    </ScalarVariable>
    <ScalarVariable name="soc" valueReference="12" description="Battery state of charge" causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <ScalarVariable name="V_bat" valueReference="13" description="Battery (chopper supply) voltage (plausible [12, 1000] V)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="V" min="1" start="400"/>
    </ScalarVariable>
    <ScalarVariable name="R" valueReference="14" description="Armature resistance (plausible [0.005, 1] Ohm)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Ohm" min="0.0001" start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="L" valueReference="15" description="Armature inductance (plausible [0.00001, 0.1] H)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="H" min="0.000001" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="K" valueReference="16" description="Motor constant (back-EMF and torque constant) (plausible [0.05, 5] V.s/rad)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="V.s/rad" min="0.001" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="B" valueReference="17" description="Viscous friction at the motor shaft (plausible [0, 0.5] N.m.s/rad)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" min="0" start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="N" valueReference="18" description="Reduction ratio motor : wheel (plausible [1, 20])" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0.1" start="4"/>
    </ScalarVariable>
    <ScalarVariable name="eta" valueReference="19" description="Gear efficiency (plausible [0.7, 1])" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0.01" max="1" start="0.95"/>
    </ScalarVariable>
    <ScalarVariable name="I_max" valueReference="20" description="Current limit (plausible [10, 2000] A)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="A" min="0.1" start="450"/>
    </ScalarVariable>
    <ScalarVariable name="P_max" valueReference="21" description="Rated air-gap power K·omega_m·|i| (shown in kW; plausible [1000, 300000] W)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="W" displayUnit="kW" min="1" start="55927"/>
    </ScalarVariable>
    <ScalarVariable name="tau_i" valueReference="22" description="Time constant of the current loop (plausible [0.0001, 0.05] s)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0.00001" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="omega_declutch" valueReference="23" description="Wheel speed above which the drive declutches (shown in rpm; plausible [20, 1000] rad/s)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" displayUnit="rpm" min="1" start="194.2"/>
    </ScalarVariable>
    <ScalarVariable name="E_bat" valueReference="24" description="Usable battery energy (shown in kWh; plausible [3600000, 720000000] J)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="J" displayUnit="kWh" min="3600" start="72000000"/>
    </ScalarVariable>
    <ScalarVariable name="soc0" valueReference="25" description="Initial state of charge" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0" max="1" start="0.9"/>
    </ScalarVariable>
    <ScalarVariable name="i0" valueReference="26" description="Initial armature current (a trimmed start: the current of the initial torque demand)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="A" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="enable" valueReference="0" description="Clutch closed: the drive may apply torque" causality="input" variability="discrete">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="soc_limits_drive" valueReference="1" description="When true the drive declutches at SOC 0" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="2 28" dependenciesKind="dependent dependent"/>
      <Unknown index="4" dependencies="2 28" dependenciesKind="dependent dependent"/>
      <Unknown index="5" dependencies="2 28" dependenciesKind="dependent dependent"/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies="2 28" dependenciesKind="dependent dependent"/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies="2 28" dependenciesKind="dependent dependent"/>
      <Unknown index="11" dependencies="2 28" dependenciesKind="dependent dependent"/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3" dependencies="2 14 17 18 19 20 22 24 26 27 28 29" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="4" dependencies="2 14 15 17 18 19 20 21 22 24 26 28 29" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="5" dependencies="2 14 15 17 18 19 20 21 22 24 26 28 29" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="6" dependencies="27" dependenciesKind="dependent"/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies="2 14 17 19 24 26 28 29" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies="2 14 17 18 19 22 24 26 27 28 29" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="11" dependencies="2 14 17 18 19 20 22 24 26 27 28 29" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies="26" dependenciesKind="dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
