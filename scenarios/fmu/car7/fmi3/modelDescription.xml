<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="car7" instantiationToken="{car7-fmi3-0001}" description="Linear 7-DOF ride model written from twincar docs/model.md" generationTool="hand-written" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="car7"/>
  <CoSimulation modelIdentifier="car7" canHandleVariableCommunicationStepSize="true"/>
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
    <Float64 name="time" valueReference="999" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="m_body" valueReference="0" description="sprung mass" causality="parameter" variability="tunable" unit="kg" start="1200.0"/>
    <Float64 name="I_roll" valueReference="1" description="roll inertia" causality="parameter" variability="tunable" unit="kg.m2" start="450.0"/>
    <Float64 name="I_pitch" valueReference="2" description="pitch inertia" causality="parameter" variability="tunable" unit="kg.m2" start="2000.0"/>
    <Float64 name="a" valueReference="3" description="CG to front axle" causality="parameter" variability="tunable" unit="m" start="1.2"/>
    <Float64 name="b" valueReference="4" description="CG to rear axle" causality="parameter" variability="tunable" unit="m" start="1.5"/>
    <Float64 name="track_f" valueReference="5" description="front track" causality="parameter" variability="tunable" unit="m" start="1.5"/>
    <Float64 name="track_r" valueReference="6" description="rear track" causality="parameter" variability="tunable" unit="m" start="1.5"/>
    <Float64 name="g" valueReference="7" description="gravity" causality="parameter" variability="tunable" unit="m/s2" start="9.81"/>
    <Float64 name="m_wheel_f" valueReference="8" description="front unsprung mass per wheel" causality="parameter" variability="tunable" unit="kg" start="40.0"/>
    <Float64 name="m_wheel_r" valueReference="9" description="rear unsprung mass per wheel" causality="parameter" variability="tunable" unit="kg" start="35.0"/>
    <Float64 name="k_spring_f" valueReference="10" description="front spring rate at the wheel" causality="parameter" variability="tunable" unit="N/m" start="20000.0"/>
    <Float64 name="k_spring_r" valueReference="11" description="rear spring rate at the wheel" causality="parameter" variability="tunable" unit="N/m" start="18000.0"/>
    <Float64 name="c_damper_f" valueReference="12" description="front damping at the wheel" causality="parameter" variability="tunable" unit="N.s/m" start="1500.0"/>
    <Float64 name="c_damper_r" valueReference="13" description="rear damping at the wheel" causality="parameter" variability="tunable" unit="N.s/m" start="1300.0"/>
    <Float64 name="k_tyre_f" valueReference="14" description="front tyre stiffness" causality="parameter" variability="tunable" unit="N/m" start="200000.0"/>
    <Float64 name="k_tyre_r" valueReference="15" description="rear tyre stiffness" causality="parameter" variability="tunable" unit="N/m" start="200000.0"/>
    <Float64 name="c_tyre_f" valueReference="16" description="front tyre damping" causality="parameter" variability="tunable" unit="N.s/m" start="0.0"/>
    <Float64 name="c_tyre_r" valueReference="17" description="rear tyre damping" causality="parameter" variability="tunable" unit="N.s/m" start="0.0"/>
    <Float64 name="k_bar_f" valueReference="18" description="front anti-roll bar" causality="parameter" variability="tunable" unit="N.m/rad" start="0.0"/>
    <Float64 name="k_bar_r" valueReference="19" description="rear anti-roll bar" causality="parameter" variability="tunable" unit="N.m/rad" start="0.0"/>
    <Float64 name="road_fl" valueReference="100" description="road height under the wheel" causality="input" unit="m" start="0.0"/>
    <Float64 name="road_fr" valueReference="101" description="road height under the wheel" causality="input" unit="m" start="0.0"/>
    <Float64 name="road_rl" valueReference="102" description="road height under the wheel" causality="input" unit="m" start="0.0"/>
    <Float64 name="road_rr" valueReference="103" description="road height under the wheel" causality="input" unit="m" start="0.0"/>
    <Float64 name="road_rate_fl" valueReference="104" description="rate of the road height" causality="input" unit="m/s" start="0.0"/>
    <Float64 name="road_rate_fr" valueReference="105" description="rate of the road height" causality="input" unit="m/s" start="0.0"/>
    <Float64 name="road_rate_rl" valueReference="106" description="rate of the road height" causality="input" unit="m/s" start="0.0"/>
    <Float64 name="road_rate_rr" valueReference="107" description="rate of the road height" causality="input" unit="m/s" start="0.0"/>
    <Float64 name="der(road_fl)" valueReference="110" description="the height's first derivative over the coming step" causality="input" unit="m/s" start="0.0" derivative="100"/>
    <Float64 name="der(road_fr)" valueReference="111" description="the height's first derivative over the coming step" causality="input" unit="m/s" start="0.0" derivative="101"/>
    <Float64 name="der(road_rl)" valueReference="112" description="the height's first derivative over the coming step" causality="input" unit="m/s" start="0.0" derivative="102"/>
    <Float64 name="der(road_rr)" valueReference="113" description="the height's first derivative over the coming step" causality="input" unit="m/s" start="0.0" derivative="103"/>
    <Float64 name="body.z" valueReference="200" description="CG height above the road" causality="output" unit="m"/>
    <Float64 name="body.roll_deg" valueReference="201" description="roll, left side up" causality="output" unit="deg"/>
    <Float64 name="body.pitch" valueReference="202" description="pitch, nose down" causality="output" unit="rad"/>
    <Float64 name="body.az" valueReference="203" description="heave acceleration" causality="output" unit="m/s2"/>
    <Float64 name="body.roll_acc" valueReference="204" description="roll acceleration" causality="output" unit="rad/s2"/>
    <Float64 name="body.pitch_acc" valueReference="205" description="pitch acceleration" causality="output" unit="rad/s2"/>
    <Float64 name="wheel_fl.z" valueReference="206" description="wheel heave from rest" causality="output" unit="m"/>
    <Float64 name="wheel_fr.z" valueReference="207" description="wheel heave from rest" causality="output" unit="m"/>
    <Float64 name="wheel_rl.z" valueReference="208" description="wheel heave from rest" causality="output" unit="m"/>
    <Float64 name="wheel_rr.z" valueReference="209" description="wheel heave from rest" causality="output" unit="m"/>
    <Float64 name="susp_fl.defl" valueReference="210" description="suspension compression from rest" causality="output" unit="m"/>
    <Float64 name="susp_fr.defl" valueReference="211" description="suspension compression from rest" causality="output" unit="m"/>
    <Float64 name="susp_rl.defl" valueReference="212" description="suspension compression from rest" causality="output" unit="m"/>
    <Float64 name="susp_rr.defl" valueReference="213" description="suspension compression from rest" causality="output" unit="m"/>
    <Float64 name="tyre_fl.Fz" valueReference="214" description="total tyre load" causality="output" unit="N"/>
    <Float64 name="tyre_fr.Fz" valueReference="215" description="total tyre load" causality="output" unit="N"/>
    <Float64 name="tyre_rl.Fz" valueReference="216" description="total tyre load" causality="output" unit="N"/>
    <Float64 name="tyre_rr.Fz" valueReference="217" description="total tyre load" causality="output" unit="N"/>
    <Float64 name="x[0]" valueReference="300" description="state about equilibrium" causality="local" start="0.0" initial="exact"/>
    <Float64 name="x[1]" valueReference="301" description="state about equilibrium" causality="local" start="0.0" initial="exact"/>
    <Float64 name="x[2]" valueReference="302" description="state about equilibrium" causality="local" start="0.0" initial="exact"/>
    <Float64 name="x[3]" valueReference="303" description="state about equilibrium" causality="local" start="0.0" initial="exact"/>
    <Float64 name="x[4]" valueReference="304" description="state about equilibrium" causality="local" start="0.0" initial="exact"/>
    <Float64 name="x[5]" valueReference="305" description="state about equilibrium" causality="local" start="0.0" initial="exact"/>
    <Float64 name="x[6]" valueReference="306" description="state about equilibrium" causality="local" start="0.0" initial="exact"/>
    <Float64 name="x[7]" valueReference="307" description="state about equilibrium" causality="local" start="0.0" initial="exact"/>
    <Float64 name="x[8]" valueReference="308" description="state about equilibrium" causality="local" start="0.0" initial="exact"/>
    <Float64 name="x[9]" valueReference="309" description="state about equilibrium" causality="local" start="0.0" initial="exact"/>
    <Float64 name="x[10]" valueReference="310" description="state about equilibrium" causality="local" start="0.0" initial="exact"/>
    <Float64 name="x[11]" valueReference="311" description="state about equilibrium" causality="local" start="0.0" initial="exact"/>
    <Float64 name="x[12]" valueReference="312" description="state about equilibrium" causality="local" start="0.0" initial="exact"/>
    <Float64 name="x[13]" valueReference="313" description="state about equilibrium" causality="local" start="0.0" initial="exact"/>
    <Float64 name="der(x[0])" valueReference="400" description="state derivative" causality="local" derivative="300"/>
    <Float64 name="der(x[1])" valueReference="401" description="state derivative" causality="local" derivative="301"/>
    <Float64 name="der(x[2])" valueReference="402" description="state derivative" causality="local" derivative="302"/>
    <Float64 name="der(x[3])" valueReference="403" description="state derivative" causality="local" derivative="303"/>
    <Float64 name="der(x[4])" valueReference="404" description="state derivative" causality="local" derivative="304"/>
    <Float64 name="der(x[5])" valueReference="405" description="state derivative" causality="local" derivative="305"/>
    <Float64 name="der(x[6])" valueReference="406" description="state derivative" causality="local" derivative="306"/>
    <Float64 name="der(x[7])" valueReference="407" description="state derivative" causality="local" derivative="307"/>
    <Float64 name="der(x[8])" valueReference="408" description="state derivative" causality="local" derivative="308"/>
    <Float64 name="der(x[9])" valueReference="409" description="state derivative" causality="local" derivative="309"/>
    <Float64 name="der(x[10])" valueReference="410" description="state derivative" causality="local" derivative="310"/>
    <Float64 name="der(x[11])" valueReference="411" description="state derivative" causality="local" derivative="311"/>
    <Float64 name="der(x[12])" valueReference="412" description="state derivative" causality="local" derivative="312"/>
    <Float64 name="der(x[13])" valueReference="413" description="state derivative" causality="local" derivative="313"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="200"/>
    <Output valueReference="201"/>
    <Output valueReference="202"/>
    <Output valueReference="203"/>
    <Output valueReference="204"/>
    <Output valueReference="205"/>
    <Output valueReference="206"/>
    <Output valueReference="207"/>
    <Output valueReference="208"/>
    <Output valueReference="209"/>
    <Output valueReference="210"/>
    <Output valueReference="211"/>
    <Output valueReference="212"/>
    <Output valueReference="213"/>
    <Output valueReference="214"/>
    <Output valueReference="215"/>
    <Output valueReference="216"/>
    <Output valueReference="217"/>
    <ContinuousStateDerivative valueReference="400"/>
    <ContinuousStateDerivative valueReference="401"/>
    <ContinuousStateDerivative valueReference="402"/>
    <ContinuousStateDerivative valueReference="403"/>
    <ContinuousStateDerivative valueReference="404"/>
    <ContinuousStateDerivative valueReference="405"/>
    <ContinuousStateDerivative valueReference="406"/>
    <ContinuousStateDerivative valueReference="407"/>
    <ContinuousStateDerivative valueReference="408"/>
    <ContinuousStateDerivative valueReference="409"/>
    <ContinuousStateDerivative valueReference="410"/>
    <ContinuousStateDerivative valueReference="411"/>
    <ContinuousStateDerivative valueReference="412"/>
    <ContinuousStateDerivative valueReference="413"/>
  </ModelStructure>
</fmiModelDescription>
