<?xml version="1.0" encoding="UTF-8"?>
<!-- Hand-written fixture in the shape of a Reference-FMUs FMI 2.0 model description
     (ME + CS, source files, annotations), used to prove the reader is lenient. -->
<fmiModelDescription
  xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
  fmiVersion="2.0"
  modelName="BouncingBall"
  description="A ball dropped from 1 m that bounces on the ground"
  guid="{5e3a7a0f-2b1c-4d7e-9f00-6b8a1c2d3e4f}"
  generationTool="hand-written"
  generationDateAndTime="2025-01-01T12:00:00Z"
  numberOfEventIndicators="1">

  <ModelExchange
    modelIdentifier="BouncingBall"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true">
    <SourceFiles>
      <File name="all.c"/>
    </SourceFiles>
  </ModelExchange>

  <CoSimulation
    modelIdentifier="BouncingBall"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="1"
    canSerializeFMUstate="true">
    <SourceFiles>
      <File name="all.c"/>
    </SourceFiles>
  </CoSimulation>

  <UnitDefinitions>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>

  <TypeDefinitions>
    <SimpleType name="Position">
      <Real quantity="Position" unit="m"/>
    </SimpleType>
    <SimpleType name="Velocity">
      <Real quantity="Velocity" unit="m/s"/>
    </SimpleType>
    <SimpleType name="Acceleration">
      <Real quantity="Acceleration" unit="m/s2"/>
    </SimpleType>
  </TypeDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Log events"/>
    <Category name="logStatusError" description="Log error messages"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="3" stepSize="1e-2"/>

  <VendorAnnotations>
    <Tool name="hand-written">
      <Settings mode="fancy"><Nested deep="yes">text &amp; <![CDATA[<not xml>]]></Nested></Settings>
    </Tool>
  </VendorAnnotations>

  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous" description="Simulation time">
      <Real unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="h" valueReference="1" causality="output" variability="continuous" initial="exact" description="Position of the ball">
      <Real declaredType="Position" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="der(h)" valueReference="2" causality="local" variability="continuous" description="Derivative of h">
      <Real declaredType="Velocity" derivative="2"/>
    </ScalarVariable>
    <ScalarVariable name="v" valueReference="3" causality="output" variability="continuous" initial="exact" description="Velocity of the ball">
      <Real declaredType="Velocity" start="0" reinit="true"/>
      <Annotations>
        <Tool name="hand-written"><Plot color="red"/></Tool>
      </Annotations>
    </ScalarVariable>
    <ScalarVariable name="der(v)" valueReference="4" causality="local" variability="continuous" description="Derivative of v">
      <Real declaredType="Acceleration" derivative="4"/>
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="5" causality="parameter" variability="fixed" initial="exact" description="Gravity acting on the ball">
      <Real declaredType="Acceleration" start="-9.81"/>
    </ScalarVariable>
    <ScalarVariable name="e" valueReference="6" causality="parameter" variability="tunable" initial="exact" description="Coefficient of restitution">
      <Real start="0.7" min="0.5" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="v_min" valueReference="7" variability="constant" description="Velocity below which the ball stops bouncing">
      <Real declaredType="Velocity" start="0.1"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="2"/>
      <Unknown index="4"/>
    </Outputs>
    <Derivatives>
      <Unknown index="3" dependencies="4" dependenciesKind="dependent"/>
      <Unknown index="5" dependencies="6" dependenciesKind="fixed"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3" dependencies="4" dependenciesKind="dependent"/>
      <Unknown index="5" dependencies="6" dependenciesKind="dependent"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
