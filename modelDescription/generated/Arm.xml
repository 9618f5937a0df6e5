<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Arm" guid="{fbb3a46a-1536-5939-9bd5-5d1cfbee2cd6}" description="Rigid two-link arm in a vertical plane with the piston masses, piston friction and piston weight of its two cylinders (the plant split at its power bond; 4 states). Inputs: the hydraulic joint torques, interpolated over a step from their derivatives (order 2); outputs: joint angles and velocities." author="hydroarm" version="0.1.0" license="MIT OR Apache-2.0" generationTool="hydroarm fmi2-export 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Arm" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="deg/s" factor="57.29577951308232"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
      <DisplayUnit name="mm" factor="1000"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="m2">
      <BaseUnit m="2"/>
    </Unit>
    <Unit name="m3">
      <BaseUnit m="3"/>
    </Unit>
    <Unit name="m3/s">
      <BaseUnit m="3" s="-1"/>
      <DisplayUnit name="L/min" factor="60000"/>
    </Unit>
    <Unit name="m3/(s.Pa)">
      <BaseUnit kg="-1" m="4" s="1"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="kg/m3">
      <BaseUnit kg="1" m="-3"/>
    </Unit>
    <Unit name="N.s/m">
      <BaseUnit kg="1" s="-1"/>
    </Unit>
    <Unit name="Pa">
      <BaseUnit kg="1" m="-1" s="-2"/>
      <DisplayUnit name="bar" factor="0.00001"/>
    </Unit>
    <Unit name="V">
      <BaseUnit kg="1" m="2" s="-3" A="-1"/>
    </Unit>
    <Unit name="m/V">
      <BaseUnit kg="-1" m="-1" s="3" A="1"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Informational messages: initialization results, solver settings"/>
    <Category name="logStatusWarning" description="Reasons for fmi2Warning"/>
    <Category name="logStatusDiscard" description="Reasons for fmi2Discard"/>
    <Category name="logStatusError" description="Reasons for fmi2Error"/>
    <Category name="logStatusFatal" description="Reasons for fmi2Fatal"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="2.6" stepSize="0.0001"/>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" description="Simulation time" causality="independent" variability="continuous">
      <Real unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="joint[1].tau" valueReference="1" description="Hydraulic torque on joint 1 (from the drive)" causality="input" variability="continuous">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="joint[2].tau" valueReference="2" description="Hydraulic torque on joint 2 (from the drive)" causality="input" variability="continuous">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="joint[1].q" valueReference="3" description="Angle of link 1 from the horizontal" causality="output" variability="continuous">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="joint[2].q" valueReference="4" description="Angle of link 2 relative to link 1" causality="output" variability="continuous">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="joint[1].dq" valueReference="5" description="Angular velocity of joint 1" causality="output" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="joint[2].dq" valueReference="6" description="Angular velocity of joint 2" causality="output" variability="continuous">
      <Real unit="rad/s" displayUnit="deg/s"/>
    </ScalarVariable>
    <ScalarVariable name="arm.g" valueReference="7" description="Gravitational acceleration in the plane of motion" causality="parameter" variability="fixed">
      <Real unit="m/s2" min="0" start="9.81"/>
    </ScalarVariable>
    <ScalarVariable name="arm.l[1]" valueReference="8" description="Length of link 1, joint 1 to joint 2" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="0.6"/>
    </ScalarVariable>
    <ScalarVariable name="arm.l[2]" valueReference="9" description="Length of link 2, joint 2 to tip" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="arm.m[1]" valueReference="10" description="Mass of link 1 (includes cylinder 2 and valve 2)" causality="parameter" variability="fixed">
      <Real unit="kg" min="0" start="20"/>
    </ScalarVariable>
    <ScalarVariable name="arm.m[2]" valueReference="11" description="Mass of link 2 (includes the tool, not the payload)" causality="parameter" variability="fixed">
      <Real unit="kg" min="0" start="10"/>
    </ScalarVariable>
    <ScalarVariable name="arm.lc[1]" valueReference="12" description="Distance joint 1 to the centre of mass of link 1" causality="parameter" variability="fixed">
      <Real unit="m" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="arm.lc[2]" valueReference="13" description="Distance joint 2 to the centre of mass of link 2" causality="parameter" variability="fixed">
      <Real unit="m" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="arm.I[1]" valueReference="14" description="Inertia of link 1 about its centre of mass" causality="parameter" variability="fixed">
      <Real unit="kg.m2" min="0" start="0.6"/>
    </ScalarVariable>
    <ScalarVariable name="arm.I[2]" valueReference="15" description="Inertia of link 2 about its centre of mass" causality="parameter" variability="fixed">
      <Real unit="kg.m2" min="0" start="0.25"/>
    </ScalarVariable>
    <ScalarVariable name="mount[1].c" valueReference="16" description="Cylinder 1: distance joint 1 to the base pivot" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="0.35"/>
    </ScalarVariable>
    <ScalarVariable name="mount[1].beta" valueReference="17" description="Cylinder 1: angle of the base pivot in the world frame" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="-1.5707963267948966"/>
    </ScalarVariable>
    <ScalarVariable name="mount[1].d" valueReference="18" description="Cylinder 1: distance joint 1 to the rod-end pivot on link 1" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="0.15"/>
    </ScalarVariable>
    <ScalarVariable name="mount[1].alpha" valueReference="19" description="Cylinder 1: angle of the rod-end pivot relative to the link-1 axis" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="mount[1].q_mid" valueReference="20" description="Joint-1 angle at which piston 1 is centred" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="0.1308996938995747"/>
    </ScalarVariable>
    <ScalarVariable name="mount[2].c" valueReference="21" description="Cylinder 2: distance joint 2 to the base pivot on link 1" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="0.3"/>
    </ScalarVariable>
    <ScalarVariable name="mount[2].beta" valueReference="22" description="Cylinder 2: angle of the base pivot in the link-1 frame" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="3.5779249665883754"/>
    </ScalarVariable>
    <ScalarVariable name="mount[2].d" valueReference="23" description="Cylinder 2: distance joint 2 to the rod-end pivot on link 2" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="mount[2].alpha" valueReference="24" description="Cylinder 2: angle of the rod-end pivot relative to the link-2 axis" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="-1.5707963267948966"/>
    </ScalarVariable>
    <ScalarVariable name="mount[2].q_mid" valueReference="25" description="Joint-2 angle at which piston 2 is centred" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="0.6108652381980153"/>
    </ScalarVariable>
    <ScalarVariable name="cylinder.A" valueReference="26" description="Piston annulus area of the double-rod cylinders" causality="parameter" variability="fixed">
      <Real unit="m2" min="0" start="0.0002898119222936585"/>
    </ScalarVariable>
    <ScalarVariable name="cylinder.V_t" valueReference="27" description="Oil volume of both chambers plus lines, per actuator" causality="parameter" variability="fixed">
      <Real unit="m3" min="0" start="0.00009"/>
    </ScalarVariable>
    <ScalarVariable name="piston.m" valueReference="28" description="Moving mass of piston and rods" causality="parameter" variability="fixed">
      <Real unit="kg" min="0" start="1.2"/>
    </ScalarVariable>
    <ScalarVariable name="piston.B" valueReference="29" description="Viscous friction of piston and seals" causality="parameter" variability="fixed">
      <Real unit="N.s/m" min="0" start="500"/>
    </ScalarVariable>
    <ScalarVariable name="cylinder.c_sl" valueReference="30" description="Total piston leakage coefficient" causality="parameter" variability="fixed">
      <Real unit="m3/(s.Pa)" min="0" start="3e-13"/>
    </ScalarVariable>
    <ScalarVariable name="oil.beta" valueReference="31" description="Effective bulk modulus of oil, hoses and entrained air" causality="parameter" variability="fixed">
      <Real unit="Pa" displayUnit="bar" min="0" start="1000000000"/>
    </ScalarVariable>
    <ScalarVariable name="oil.rho" valueReference="32" description="Oil density" causality="parameter" variability="fixed">
      <Real unit="kg/m3" min="0" start="870"/>
    </ScalarVariable>
    <ScalarVariable name="supply.p" valueReference="33" description="Supply pressure (the return pressure is zero)" causality="parameter" variability="fixed">
      <Real unit="Pa" displayUnit="bar" min="0" start="10000000"/>
    </ScalarVariable>
    <ScalarVariable name="valve.Q_N" valueReference="34" description="Rated valve flow at rated signal and rated valve drop" causality="parameter" variability="fixed">
      <Real unit="m3/s" displayUnit="L/min" min="0" start="0.00008333333333333333"/>
    </ScalarVariable>
    <ScalarVariable name="valve.dp_N" valueReference="35" description="Rated total valve pressure drop" causality="parameter" variability="fixed">
      <Real unit="Pa" displayUnit="bar" min="0" start="7000000"/>
    </ScalarVariable>
    <ScalarVariable name="valve.u_max" valueReference="36" description="Rated and saturation input voltage" causality="parameter" variability="fixed">
      <Real unit="V" min="0" start="10"/>
    </ScalarVariable>
    <ScalarVariable name="valve.x_vmax" valueReference="37" description="Spool displacement at the rated voltage" causality="parameter" variability="fixed">
      <Real unit="m" min="0" start="0.0004"/>
    </ScalarVariable>
    <ScalarVariable name="valve.C_d" valueReference="38" description="Orifice discharge coefficient" causality="parameter" variability="fixed">
      <Real min="0" max="1" start="0.61"/>
    </ScalarVariable>
    <ScalarVariable name="valve.delta_reg" valueReference="39" description="Regularisation pressure of the orifice square root" causality="parameter" variability="fixed">
      <Real unit="Pa" displayUnit="bar" min="0" start="100000"/>
    </ScalarVariable>
    <ScalarVariable name="valve.omega" valueReference="40" description="Servovalve natural frequency" causality="parameter" variability="fixed">
      <Real unit="rad/s" min="0" start="1193.8052083641214"/>
    </ScalarVariable>
    <ScalarVariable name="valve.xi" valueReference="41" description="Servovalve damping ratio" causality="parameter" variability="fixed">
      <Real min="0" start="0.63"/>
    </ScalarVariable>
    <ScalarVariable name="payload.m" valueReference="42" description="Point mass carried at the tip of link 2" causality="parameter" variability="fixed">
      <Real unit="kg" min="0" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="q0[1]" valueReference="43" description="Initial angle of joint 1; the arm starts at rest" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="-0.2617993877991494"/>
    </ScalarVariable>
    <ScalarVariable name="q0[2]" valueReference="44" description="Initial angle of joint 2; the arm starts at rest" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="1.2217304763960306"/>
    </ScalarVariable>
    <ScalarVariable name="solver.rtol" valueReference="45" description="Relative tolerance of dopri5 when the host sets no tolerance (the host's tolerance wins)" causality="parameter" variability="fixed">
      <Real min="1e-14" max="0.01" start="1e-9"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4" dependencies="44 45"/>
      <Unknown index="5" dependencies="44 45"/>
      <Unknown index="6" dependencies="44 45"/>
      <Unknown index="7" dependencies="44 45"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
