<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="ShiftRegister3" instantiationToken="{shift3-test-token}"
    description="A 20-cell shift register written by hand in C (physrc tests)" version="1.0">
  <CoSimulation modelIdentifier="shift3" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="gain" valueReference="1" causality="parameter" variability="fixed" start="1"/>
    <Float64 name="u" valueReference="2" causality="input" variability="continuous" start="0"/>
    <Float64 name="x" valueReference="3" causality="output" variability="discrete" description="the last 20 inputs times gain">
      <Dimension start="20"/>
    </Float64>
    <Int64 name="steps" valueReference="4" causality="output" variability="discrete"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3"/>
    <Output valueReference="4"/>
  </ModelStructure>
</fmiModelDescription>
