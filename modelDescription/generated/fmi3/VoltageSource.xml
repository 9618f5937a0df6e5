<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="VoltageSource" instantiationToken="{2206ed5c-b201-5c09-a51c-a17c9fecc252}" description="Two sinusoidal valve voltages, exact functions of time (the open-loop input of the split-plant benchmark; by default u1 = 2 sin(2 pi t), u2 = -1.5 sin(3 pi t) V)." author="hydroarm" version="0.1.0" license="MIT OR Apache-2.0" generationTool="hydroarm fmi2-export 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="VoltageSource" canGetAndSetFMUState="true" canSerializeFMUState="true" canHandleVariableCommunicationStepSize="true" hasEventMode="false" providesIntermediateUpdate="false"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="V">
      <BaseUnit kg="1" m="2" s="-3" A="-1"/>
    </Unit>
    <Unit name="Hz">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Informational messages: initialization results, solver settings"/>
    <Category name="logStatusWarning" description="Reasons for fmi2Warning"/>
    <Category name="logStatusDiscard" description="Reasons for fmi2Discard"/>
    <Category name="logStatusError" description="Reasons for fmi2Error"/>
    <Category name="logStatusFatal" description="Reasons for fmi2Fatal"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="2.6" stepSize="0.002"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" description="Simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="valve[1].u" valueReference="1" description="Voltage for servovalve 1" causality="output" variability="continuous" unit="V"/>
    <Float64 name="valve[2].u" valueReference="2" description="Voltage for servovalve 2" causality="output" variability="continuous" unit="V"/>
    <Float64 name="amplitude[1]" valueReference="3" description="Amplitude of valve[1].u" causality="parameter" variability="fixed" unit="V" start="2"/>
    <Float64 name="amplitude[2]" valueReference="4" description="Amplitude of valve[2].u" causality="parameter" variability="fixed" unit="V" start="-1.5"/>
    <Float64 name="frequency[1]" valueReference="5" description="Frequency of valve[1].u" causality="parameter" variability="fixed" unit="Hz" start="1"/>
    <Float64 name="frequency[2]" valueReference="6" description="Frequency of valve[2].u" causality="parameter" variability="fixed" unit="Hz" start="1.5"/>
    <Float64 name="phase[1]" valueReference="7" description="Phase of valve[1].u at t = 0" causality="parameter" variability="fixed" unit="rad" start="0"/>
    <Float64 name="phase[2]" valueReference="8" description="Phase of valve[2].u at t = 0" causality="parameter" variability="fixed" unit="rad" start="0"/>
    <Float64 name="offset[1]" valueReference="9" description="Constant part of valve[1].u" causality="parameter" variability="fixed" unit="V" start="0"/>
    <Float64 name="offset[2]" valueReference="10" description="Constant part of valve[2].u" causality="parameter" variability="fixed" unit="V" start="0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies=""/>
    <Output valueReference="2" dependencies=""/>
    <InitialUnknown valueReference="1" dependencies="3 4 5 6 7 8 9 10"/>
    <InitialUnknown valueReference="2" dependencies="3 4 5 6 7 8 9 10"/>
  </ModelStructure>
</fmiModelDescription>
