<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Types3" instantiationToken="{types3-test-token}"
    description="Variables of many types; outputs calculated from parameters and inputs (physrc tests)">
  <CoSimulation modelIdentifier="types3" canHandleVariableCommunicationStepSize="true"/>
  <TypeDefinitions>
    <EnumerationType name="Mode">
      <Item name="off" value="1"/>
      <Item name="on" value="2"/>
    </EnumerationType>
  </TypeDefinitions>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="k" valueReference="1" causality="parameter" variability="fixed" start="2"/>
    <Float64 name="u" valueReference="2" causality="input" variability="continuous" start="1"/>
    <Float64 name="y" valueReference="3" causality="output" variability="continuous" description="k * u"/>
    <Boolean name="flag" valueReference="4" causality="input" variability="discrete" start="false"/>
    <Boolean name="flag_out" valueReference="5" causality="output" variability="discrete" description="not flag"/>
    <Int32 name="n" valueReference="6" causality="parameter" variability="fixed" start="5"/>
    <Int32 name="count" valueReference="7" causality="output" variability="discrete" description="n + steps taken"/>
    <Int8 name="small" valueReference="8" causality="input" variability="discrete" start="-3"/>
    <Int16 name="small_out" valueReference="9" causality="output" variability="discrete" description="2 * small"/>
    <UInt64 name="big" valueReference="10" causality="parameter" variability="fixed" start="7"/>
    <UInt32 name="big_out" valueReference="11" causality="output" variability="discrete" description="big + 1"/>
    <Enumeration name="mode" declaredType="Mode" valueReference="12" causality="input" variability="discrete" start="2"/>
    <Enumeration name="mode_out" declaredType="Mode" valueReference="13" causality="output" variability="discrete"/>
    <String name="label" valueReference="14" causality="output" variability="discrete"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3"/>
    <Output valueReference="5"/>
    <Output valueReference="7"/>
    <Output valueReference="9"/>
    <Output valueReference="11"/>
    <Output valueReference="13"/>
    <Output valueReference="14"/>
  </ModelStructure>
</fmiModelDescription>
