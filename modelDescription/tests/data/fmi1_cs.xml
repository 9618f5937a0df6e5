<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="1.0" modelName="bouncingBall" modelIdentifier="bouncingBall"
  guid="{8c4e810f-3df3-4a00-8276-176fa3c9f004}" numberOfContinuousStates="2" numberOfEventIndicators="1">
  <ModelVariables>
    <ScalarVariable name="h" valueReference="0" description="height" causality="output">
      <Real start="1" fixed="true"/>
    </ScalarVariable>
    <ScalarVariable name="der(h)" valueReference="1" causality="internal">
      <Real/>
    </ScalarVariable>
  </ModelVariables>
  <Implementation>
    <CoSimulation_StandAlone>
      <Capabilities canHandleVariableCommunicationStepSize="true"/>
    </CoSimulation_StandAlone>
  </Implementation>
</fmiModelDescription>
