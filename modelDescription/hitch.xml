<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="PoweredTrailer.HitchController" guid="{cf5b47a8-16c1-5acc-acb5-5d4c1c4354b9}" description="Load-sensing hitch (2-D spring-damper, load cell) and the trailer's force controller (off, P, PI, PID, PI + road-load feed-forward) asking the drive for a wheel torque (spec §4)" generationTool="powered-trailer 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="hitch" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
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
    <Unit name="m2">
      <BaseUnit m="2"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg/m3">
      <BaseUnit kg="1" m="-3"/>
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
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m/N">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="N.m/(N.s)">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="N.m.s/N">
      <BaseUnit m="1" s="1"/>
    </Unit>
    <Unit name="N.s">
      <BaseUnit kg="1" m="1" s="-1"/>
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
    <ScalarVariable name="car_hitch_x" valueReference="0" description="Car's hitch ball, ground X" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="car_hitch_y" valueReference="1" description="Car's hitch ball, ground Y" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="car_hitch_vx" valueReference="2" description="Car's hitch ball velocity, ground X (shown in km/h)" causality="input" variability="continuous">
      <Real unit="m/s" displayUnit="km/h" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="car_hitch_vy" valueReference="3" description="Car's hitch ball velocity, ground Y (shown in km/h)" causality="input" variability="continuous">
      <Real unit="m/s" displayUnit="km/h" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="tongue_x" valueReference="4" description="Trailer's coupler, ground X" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="tongue_y" valueReference="5" description="Trailer's coupler, ground Y" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="tongue_vx" valueReference="6" description="Trailer's coupler velocity, ground X (shown in km/h)" causality="input" variability="continuous">
      <Real unit="m/s" displayUnit="km/h" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="tongue_vy" valueReference="7" description="Trailer's coupler velocity, ground Y (shown in km/h)" causality="input" variability="continuous">
      <Real unit="m/s" displayUnit="km/h" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="psi_car" valueReference="8" description="Car heading (shown in deg)" causality="input" variability="continuous">
      <Real declaredType="Angle" unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="psi_trailer" valueReference="9" description="Trailer heading (shown in deg)" causality="input" variability="continuous">
      <Real declaredType="Angle" unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="omega_wheel" valueReference="10" description="Trailer drive-wheel speed (feed-forward) (shown in rpm)" causality="input" variability="continuous">
      <Real unit="rad/s" displayUnit="rpm" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="tau_available" valueReference="11" description="Drive's largest driving wheel torque now" causality="input" variability="continuous">
      <Real unit="N.m" min="0" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="tau_regen_available" valueReference="12" description="Drive's largest braking wheel torque now (magnitude)" causality="input" variability="continuous">
      <Real unit="N.m" min="0" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="F_drive_max" valueReference="13" description="Trailer tyre's traction limit when driving" causality="input" variability="continuous">
      <Real unit="N" min="0" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="F_ref" valueReference="14" description="Hitch-force set point (the paper: 0)" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="F_car_x" valueReference="15" description="Hitch force on the car, ground X" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="F_car_y" valueReference="16" description="Hitch force on the car, ground Y" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="F_trailer_x" valueReference="17" description="Hitch force on the trailer, ground X" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="F_trailer_y" valueReference="18" description="Hitch force on the trailer, ground Y" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="F_axial" valueReference="19" description="True axial hitch force along the trailer, positive when the car pulls" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="F_load_cell" valueReference="20" description="Measured axial force: lagged, with bias and noise" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="phi" valueReference="21" description="Articulation (hitch) angle psi_car - psi_trailer, wrapped into (-pi, pi] (shown in deg)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Angle" unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="delta_t" valueReference="22" description="Steering angle of the trailer's front wheel (= phi) (shown in deg)" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Angle" unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="tau_cmd" valueReference="23" description="Wheel-torque demand to the drive (last controller sample)" causality="output" variability="discrete" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="k" valueReference="24" description="Hitch spring stiffness (plausible [10000, 10000000] N/m)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" min="1" start="200000"/>
    </ScalarVariable>
    <ScalarVariable name="c" valueReference="25" description="Hitch damping (plausible [0, 100000] N.s/m)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" min="0" start="10000"/>
    </ScalarVariable>
    <ScalarVariable name="tau_lc" valueReference="26" description="Load-cell time constant (plausible [0.0001, 0.1] s)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0.00001" start="0.005"/>
    </ScalarVariable>
    <ScalarVariable name="sigma_lc" valueReference="27" description="Load-cell noise standard deviation (plausible [0, 100] N)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" min="0" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="bias" valueReference="28" description="Load-cell bias (plausible [-100, 100] N)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="Kp" valueReference="29" description="Proportional gain" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/N" min="0" start="1.2"/>
    </ScalarVariable>
    <ScalarVariable name="Ki" valueReference="30" description="Integral gain" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/(N.s)" min="0" start="10"/>
    </ScalarVariable>
    <ScalarVariable name="Kd" valueReference="31" description="Derivative gain (mode 3)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/N" min="0" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="tau_d" valueReference="32" description="Derivative filter time constant (plausible [0.0001, 0.1] s)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0.00001" start="0.004"/>
    </ScalarVariable>
    <ScalarVariable name="T_t" valueReference="33" description="Anti-windup tracking time (plausible [0.001, 1] s)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0.00001" start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="int_e0" valueReference="34" description="Initial value of the error integral (trim)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="F_lc0" valueReference="35" description="Initial load-cell state (trim)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="T_s" valueReference="36" description="Controller sample time (plausible [0.0001, 0.02] s)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0.00001" max="0.1" start="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="r_w" valueReference="37" description="Drive-wheel radius of the controller's model (plausible [0.1, 0.5] m)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.01" start="0.1905"/>
    </ScalarVariable>
    <ScalarVariable name="ff_m" valueReference="38" description="Trailer mass of the feed-forward model (plausible [100, 3000] kg)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="1" start="1500"/>
    </ScalarVariable>
    <ScalarVariable name="ff_Crr" valueReference="39" description="Rolling-resistance coefficient of the feed-forward model (plausible [0.005, 0.05])" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0" start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="ff_Cd" valueReference="40" description="Drag coefficient of the feed-forward model (plausible [0.1, 1.5])" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="ff_A" valueReference="41" description="Frontal area of the feed-forward model (plausible [0.2, 5] m2)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m2" min="0" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="ff_rho" valueReference="42" description="Air density of the feed-forward model (plausible [0.9, 1.4] kg/m3)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg/m3" min="0" start="1.2"/>
    </ScalarVariable>
    <ScalarVariable name="F_brake_cmd" valueReference="43" description="Service-brake demand to the trailer: the braking the drive cannot regenerate (last controller sample, spec §8.3)" causality="output" variability="discrete" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="F_brake_max" valueReference="44" description="The trailer's largest service-brake force (linked to the trailer's, spec §8.3) (plausible [0, 20000] N)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" min="0" start="6000"/>
    </ScalarVariable>
    <ScalarVariable name="mode" valueReference="0" description="Controller: 0 off (towed), 1 P, 2 PI, 3 PID, 4 PI + feed-forward" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" max="4" start="4"/>
    </ScalarVariable>
    <ScalarVariable name="seed" valueReference="1" description="Seed of the load-cell noise" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1"/>
    </ScalarVariable>
    <ScalarVariable name="enable" valueReference="0" description="Clutch command to the drive (false in mode 0)" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="brake" valueReference="1" description="Command the trailer's service brake with the braking the drive cannot regenerate (spec §8.3; default off: the paper's trailer has no brake)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="16" dependencies="1 3 5 7" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="17" dependencies="2 4 6 8" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="18" dependencies="1 3 5 7" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="19" dependencies="2 4 6 8" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="20" dependencies="1 2 3 4 5 6 7 8 10" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="21" dependencies=""/>
      <Unknown index="22" dependencies="9 10" dependenciesKind="dependent dependent"/>
      <Unknown index="23" dependencies="9 10" dependenciesKind="dependent dependent"/>
      <Unknown index="24" dependencies=""/>
      <Unknown index="44" dependencies=""/>
      <Unknown index="48" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="16" dependencies="1 3 5 7 25 26" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="17" dependencies="2 4 6 8 25 26" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="18" dependencies="1 3 5 7 25 26" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="19" dependencies="2 4 6 8 25 26" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="20" dependencies="1 2 3 4 5 6 7 8 10 25 26" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="21" dependencies="29 36" dependenciesKind="dependent dependent"/>
      <Unknown index="22" dependencies="9 10" dependenciesKind="dependent dependent"/>
      <Unknown index="23" dependencies="9 10" dependenciesKind="dependent dependent"/>
      <Unknown index="24" dependencies=""/>
      <Unknown index="44" dependencies=""/>
      <Unknown index="48" dependencies="46" dependenciesKind="dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
