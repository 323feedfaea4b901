<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="car7" guid="{car7-fmi2-0001}" description="Linear 7-DOF ride model written from twincar docs/model.md" generationTool="hand-written" variableNamingConvention="structured" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="car7" canGetAndSetFMUstate="false"/>
  <CoSimulation modelIdentifier="car7" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" maxOutputDerivativeOrder="0"/>
  <UnitDefinitions>
    <Unit name="1/s"/>
    <Unit name="N"/>
    <Unit name="N.m/rad"/>
    <Unit name="N.s/m"/>
    <Unit name="N/m"/>
    <Unit name="deg"/>
    <Unit name="kg"/>
    <Unit name="kg.m2"/>
    <Unit name="m"/>
    <Unit name="m/s"/>
    <Unit name="m/s2"/>
    <Unit name="rad"/>
    <Unit name="rad/s2"/>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="3" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="m_body" valueReference="0" description="sprung mass" causality="parameter" variability="tunable" initial="exact"><Real unit="kg" start="1200.0"/></ScalarVariable>
    <ScalarVariable name="I_roll" valueReference="1" description="roll inertia" causality="parameter" variability="tunable" initial="exact"><Real unit="kg.m2" start="450.0"/></ScalarVariable>
    <ScalarVariable name="I_pitch" valueReference="2" description="pitch inertia" causality="parameter" variability="tunable" initial="exact"><Real unit="kg.m2" start="2000.0"/></ScalarVariable>
    <ScalarVariable name="a" valueReference="3" description="CG to front axle" causality="parameter" variability="tunable" initial="exact"><Real unit="m" start="1.2"/></ScalarVariable>
    <ScalarVariable name="b" valueReference="4" description="CG to rear axle" causality="parameter" variability="tunable" initial="exact"><Real unit="m" start="1.5"/></ScalarVariable>
    <ScalarVariable name="track_f" valueReference="5" description="front track" causality="parameter" variability="tunable" initial="exact"><Real unit="m" start="1.5"/></ScalarVariable>
    <ScalarVariable name="track_r" valueReference="6" description="rear track" causality="parameter" variability="tunable" initial="exact"><Real unit="m" start="1.5"/></ScalarVariable>
    <ScalarVariable name="g" valueReference="7" description="gravity" causality="parameter" variability="tunable" initial="exact"><Real unit="m/s2" start="9.81"/></ScalarVariable>
    <ScalarVariable name="m_wheel_f" valueReference="8" description="front unsprung mass per wheel" causality="parameter" variability="tunable" initial="exact"><Real unit="kg" start="40.0"/></ScalarVariable>
    <ScalarVariable name="m_wheel_r" valueReference="9" description="rear unsprung mass per wheel" causality="parameter" variability="tunable" initial="exact"><Real unit="kg" start="35.0"/></ScalarVariable>
    <ScalarVariable name="k_spring_f" valueReference="10" description="front spring rate at the wheel" causality="parameter" variability="tunable" initial="exact"><Real unit="N/m" start="20000.0"/></ScalarVariable>
    <ScalarVariable name="k_spring_r" valueReference="11" description="rear spring rate at the wheel" causality="parameter" variability="tunable" initial="exact"><Real unit="N/m" start="18000.0"/></ScalarVariable>
    <ScalarVariable name="c_damper_f" valueReference="12" description="front damping at the wheel" causality="parameter" variability="tunable" initial="exact"><Real unit="N.s/m" start="1500.0"/></ScalarVariable>
    <ScalarVariable name="c_damper_r" valueReference="13" description="rear damping at the wheel" causality="parameter" variability="tunable" initial="exact"><Real unit="N.s/m" start="1300.0"/></ScalarVariable>
    <ScalarVariable name="k_tyre_f" valueReference="14" description="front tyre stiffness" causality="parameter" variability="tunable" initial="exact"><Real unit="N/m" start="200000.0"/></ScalarVariable>
    <ScalarVariable name="k_tyre_r" valueReference="15" description="rear tyre stiffness" causality="parameter" variability="tunable" initial="exact"><Real unit="N/m" start="200000.0"/></ScalarVariable>
    <ScalarVariable name="c_tyre_f" valueReference="16" description="front tyre damping" causality="parameter" variability="tunable" initial="exact"><Real unit="N.s/m" start="0.0"/></ScalarVariable>
    <ScalarVariable name="c_tyre_r" valueReference="17" description="rear tyre damping" causality="parameter" variability="tunable" initial="exact"><Real unit="N.s/m" start="0.0"/></ScalarVariable>
    <ScalarVariable name="k_bar_f" valueReference="18" description="front anti-roll bar" causality="parameter" variability="tunable" initial="exact"><Real unit="N.m/rad" start="0.0"/></ScalarVariable>
    <ScalarVariable name="k_bar_r" valueReference="19" description="rear anti-roll bar" causality="parameter" variability="tunable" initial="exact"><Real unit="N.m/rad" start="0.0"/></ScalarVariable>
    <ScalarVariable name="road_fl" valueReference="100" description="road height under the wheel" causality="input" variability="continuous"><Real unit="m" start="0.0"/></ScalarVariable>
    <ScalarVariable name="road_fr" valueReference="101" description="road height under the wheel" causality="input" variability="continuous"><Real unit="m" start="0.0"/></ScalarVariable>
    <ScalarVariable name="road_rl" valueReference="102" description="road height under the wheel" causality="input" variability="continuous"><Real unit="m" start="0.0"/></ScalarVariable>
    <ScalarVariable name="road_rr" valueReference="103" description="road height under the wheel" causality="input" variability="continuous"><Real unit="m" start="0.0"/></ScalarVariable>
    <ScalarVariable name="road_rate_fl" valueReference="104" description="rate of the road height" causality="input" variability="continuous"><Real unit="m/s" start="0.0"/></ScalarVariable>
    <ScalarVariable name="road_rate_fr" valueReference="105" description="rate of the road height" causality="input" variability="continuous"><Real unit="m/s" start="0.0"/></ScalarVariable>
    <ScalarVariable name="road_rate_rl" valueReference="106" description="rate of the road height" causality="input" variability="continuous"><Real unit="m/s" start="0.0"/></ScalarVariable>
    <ScalarVariable name="road_rate_rr" valueReference="107" description="rate of the road height" causality="input" variability="continuous"><Real unit="m/s" start="0.0"/></ScalarVariable>
    <ScalarVariable name="body.z" valueReference="200" description="CG height above the road" causality="output" variability="continuous"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="body.roll_deg" valueReference="201" description="roll, left side up" causality="output" variability="continuous"><Real unit="deg"/></ScalarVariable>
    <ScalarVariable name="body.pitch" valueReference="202" description="pitch, nose down" causality="output" variability="continuous"><Real unit="rad"/></ScalarVariable>
    <ScalarVariable name="body.az" valueReference="203" description="heave acceleration" causality="output" variability="continuous"><Real unit="m/s2"/></ScalarVariable>
    <ScalarVariable name="body.roll_acc" valueReference="204" description="roll acceleration" causality="output" variability="continuous"><Real unit="rad/s2"/></ScalarVariable>
    <ScalarVariable name="body.pitch_acc" valueReference="205" description="pitch acceleration" causality="output" variability="continuous"><Real unit="rad/s2"/></ScalarVariable>
    <ScalarVariable name="wheel_fl.z" valueReference="206" description="wheel heave from rest" causality="output" variability="continuous"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="wheel_fr.z" valueReference="207" description="wheel heave from rest" causality="output" variability="continuous"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="wheel_rl.z" valueReference="208" description="wheel heave from rest" causality="output" variability="continuous"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="wheel_rr.z" valueReference="209" description="wheel heave from rest" causality="output" variability="continuous"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="susp_fl.defl" valueReference="210" description="suspension compression from rest" causality="output" variability="continuous"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="susp_fr.defl" valueReference="211" description="suspension compression from rest" causality="output" variability="continuous"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="susp_rl.defl" valueReference="212" description="suspension compression from rest" causality="output" variability="continuous"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="susp_rr.defl" valueReference="213" description="suspension compression from rest" causality="output" variability="continuous"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="tyre_fl.Fz" valueReference="214" description="total tyre load" causality="output" variability="continuous"><Real unit="N"/></ScalarVariable>
    <ScalarVariable name="tyre_fr.Fz" valueReference="215" description="total tyre load" causality="output" variability="continuous"><Real unit="N"/></ScalarVariable>
    <ScalarVariable name="tyre_rl.Fz" valueReference="216" description="total tyre load" causality="output" variability="continuous"><Real unit="N"/></ScalarVariable>
    <ScalarVariable name="tyre_rr.Fz" valueReference="217" description="total tyre load" causality="output" variability="continuous"><Real unit="N"/></ScalarVariable>
    <ScalarVariable name="x[0]" valueReference="300" description="state about equilibrium" causality="local" variability="continuous" initial="exact"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="x[1]" valueReference="301" description="state about equilibrium" causality="local" variability="continuous" initial="exact"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="x[2]" valueReference="302" description="state about equilibrium" causality="local" variability="continuous" initial="exact"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="x[3]" valueReference="303" description="state about equilibrium" causality="local" variability="continuous" initial="exact"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="x[4]" valueReference="304" description="state about equilibrium" causality="local" variability="continuous" initial="exact"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="x[5]" valueReference="305" description="state about equilibrium" causality="local" variability="continuous" initial="exact"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="x[6]" valueReference="306" description="state about equilibrium" causality="local" variability="continuous" initial="exact"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="x[7]" valueReference="307" description="state about equilibrium" causality="local" variability="continuous" initial="exact"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="x[8]" valueReference="308" description="state about equilibrium" causality="local" variability="continuous" initial="exact"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="x[9]" valueReference="309" description="state about equilibrium" causality="local" variability="continuous" initial="exact"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="x[10]" valueReference="310" description="state about equilibrium" causality="local" variability="continuous" initial="exact"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="x[11]" valueReference="311" description="state about equilibrium" causality="local" variability="continuous" initial="exact"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="x[12]" valueReference="312" description="state about equilibrium" causality="local" variability="continuous" initial="exact"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="x[13]" valueReference="313" description="state about equilibrium" causality="local" variability="continuous" initial="exact"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="der(x[0])" valueReference="400" description="state derivative" causality="local" variability="continuous"><Real derivative="47"/></ScalarVariable>
    <ScalarVariable name="der(x[1])" valueReference="401" description="state derivative" causality="local" variability="continuous"><Real derivative="48"/></ScalarVariable>
    <ScalarVariable name="der(x[2])" valueReference="402" description="state derivative" causality="local" variability="continuous"><Real derivative="49"/></ScalarVariable>
    <ScalarVariable name="der(x[3])" valueReference="403" description="state derivative" causality="local" variability="continuous"><Real derivative="50"/></ScalarVariable>
    <ScalarVariable name="der(x[4])" valueReference="404" description="state derivative" causality="local" variability="continuous"><Real derivative="51"/></ScalarVariable>
    <ScalarVariable name="der(x[5])" valueReference="405" description="state derivative" causality="local" variability="continuous"><Real derivative="52"/></ScalarVariable>
    <ScalarVariable name="der(x[6])" valueReference="406" description="state derivative" causality="local" variability="continuous"><Real derivative="53"/></ScalarVariable>
    <ScalarVariable name="der(x[7])" valueReference="407" description="state derivative" causality="local" variability="continuous"><Real derivative="54"/></ScalarVariable>
    <ScalarVariable name="der(x[8])" valueReference="408" description="state derivative" causality="local" variability="continuous"><Real derivative="55"/></ScalarVariable>
    <ScalarVariable name="der(x[9])" valueReference="409" description="state derivative" causality="local" variability="continuous"><Real derivative="56"/></ScalarVariable>
    <ScalarVariable name="der(x[10])" valueReference="410" description="state derivative" causality="local" variability="continuous"><Real derivative="57"/></ScalarVariable>
    <ScalarVariable name="der(x[11])" valueReference="411" description="state derivative" causality="local" variability="continuous"><Real derivative="58"/></ScalarVariable>
    <ScalarVariable name="der(x[12])" valueReference="412" description="state derivative" causality="local" variability="continuous"><Real derivative="59"/></ScalarVariable>
    <ScalarVariable name="der(x[13])" valueReference="413" description="state derivative" causality="local" variability="continuous"><Real derivative="60"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="29"/><Unknown index="30"/><Unknown index="31"/><Unknown index="32"/><Unknown index="33"/><Unknown index="34"/><Unknown index="35"/><Unknown index="36"/><Unknown index="37"/><Unknown index="38"/><Unknown index="39"/><Unknown index="40"/><Unknown index="41"/><Unknown index="42"/><Unknown index="43"/><Unknown index="44"/><Unknown index="45"/><Unknown index="46"/></Outputs>
    <Derivatives><Unknown index="61"/><Unknown index="62"/><Unknown index="63"/><Unknown index="64"/><Unknown index="65"/><Unknown index="66"/><Unknown index="67"/><Unknown index="68"/><Unknown index="69"/><Unknown index="70"/><Unknown index="71"/><Unknown index="72"/><Unknown index="73"/><Unknown index="74"/></Derivatives>
  </ModelStructure>
</fmiModelDescription>
