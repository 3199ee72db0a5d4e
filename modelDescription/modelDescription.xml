<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="TunedLiquidDamper" guid="{e6e145f3-d85e-cd89-3324-bd2a21c2ac5c}" description="Tuned liquid damper: 2-D explicit ISPH sloshing tank with damping screens (base acceleration in, liquid force and wave heights out)" generationTool="tld-fmu 0.1.0" version="0.1.0" license="MIT OR Apache-2.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="TunedLiquidDamper" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1">
      <BaseUnit/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="kg/m3">
      <BaseUnit kg="1" m="-3"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="m2/s">
      <BaseUnit m="2" s="-1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Mode changes, parameter resolution, scene summary, state save/restore"/>
    <Category name="logStatusWarning" description="Warnings"/>
    <Category name="logStatusError" description="Errors: wrong call order, invalid parameters or inputs, failed steps"/>
    <Category name="logStatusFatal" description="Fatal errors: internal panics caught at the C boundary"/>
    <Category name="logAll" description="Everything"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="2.0" stepSize="0.01"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="ax" valueReference="0" description="Absolute horizontal acceleration of the tank along L (m/s2)" causality="input" variability="continuous">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="az" valueReference="1" description="Absolute vertical acceleration of the tank, up positive, gravity excluded (m/s2)" causality="input" variability="continuous">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="Fx" valueReference="2" description="Horizontal force of the liquid (walls + screens) on the tank, times breadth b; rigid liquid: -m_w ax" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="Fz" valueReference="3" description="Vertical force of the liquid on the tank, up positive; at rest -rho g h L b" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="eta_left" valueReference="4" description="Free-surface elevation above the still level at x = 0.05 L (default probe 1, D14)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="eta_center" valueReference="5" description="Free-surface elevation above the still level at x = 0.5 L (default probe 2, D14)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="eta_right" valueReference="6" description="Free-surface elevation above the still level at x = 0.95 L (default probe 3, D14)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="fluid_inside" valueReference="7" description="Fraction of fluid particles inside the tank box (containment health, 1 = all)" causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="L" valueReference="8" description="Tank interior length along the excitation" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.966"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="b" valueReference="9" description="Tank breadth across the excitation (2-D forces are multiplied by it)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.966"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="h" valueReference="10" description="Still-water depth" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.119"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="H" valueReference="11" description="Tank interior height (side walls; lid height when ceiling)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.42"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="ceiling" valueReference="12" description="A lid at H (limited freeboard); false = open top" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="screens" valueReference="13" description="Screen positions as fractions of L separated by commas or semicolons (or, without either, by blanks), e.g. &quot;0.4,0.6&quot;; empty = no screens" causality="parameter" variability="fixed" initial="exact">
      <String start="0.4,0.6"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="Cl" valueReference="14" description="Screen pressure-loss coefficient (all screens, D12)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="2.16"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="Cm" valueReference="15" description="Screen added-mass coefficient (all screens, D12); acts only on screens whose area (a scene field, 0 by default) is &gt; 0" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.0"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="dp" valueReference="16" description="Particle spacing (overridden by preset)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.007"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="h_dp" valueReference="17" description="Smoothing length over particle spacing h/dp (D1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="1.4"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="dt" valueReference="18" description="Internal SPH time step: the liquid advances on its own grid of steps dt, whatever the communication steps (overridden by preset; left unset, capped at the tank&apos;s stable step)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="0.0005"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="rho" valueReference="19" description="Liquid density" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg/m3" start="1000.0"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="nu" valueReference="20" description="Kinematic viscosity (0 switches viscosity off)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m2/s" start="1e-6"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="g" valueReference="21" description="Gravitational acceleration along -z" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="9.81"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="scene" valueReference="22" description="Optional scene (TOML): inline TOML text (any text with a line break, [ or =), or a TOML file named in the FMU&apos;s resources/, by an absolute path or a file: URI; empty = the default T3 tank; scalars set by the host override it" causality="parameter" variability="fixed" initial="exact">
      <String start=""/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="preset" valueReference="23" description="Accuracy preset draft, standard, fine (explicit pressure) or accurate (converged pressure); overrides dp, dt and the pressure scheme; empty = use dp and dt" causality="parameter" variability="fixed" initial="exact">
      <String start=""/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3" dependencies="9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="4" dependencies="9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="5" dependencies="9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="6" dependencies="9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="7" dependencies="9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="8" dependencies="9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
