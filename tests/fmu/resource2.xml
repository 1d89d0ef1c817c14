<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Resource2" guid="{resource2-test-guid}"
    description="Reads resources/y.txt at instantiation (physrc tests)" version="1.0">
  <CoSimulation modelIdentifier="resource2" canHandleVariableCommunicationStepSize="true"/>
  <TypeDefinitions>
    <SimpleType name="Found"><Enumeration><Item name="yes" value="1"/><Item name="no" value="2"/></Enumeration></SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="y" valueReference="0" causality="output" variability="discrete" initial="calculated" description="the first byte of resources/y.txt"><Integer/></ScalarVariable>
    <ScalarVariable name="found" valueReference="1" causality="output" variability="discrete" initial="calculated"><Enumeration declaredType="Found"/></ScalarVariable>
    <ScalarVariable name="upper" valueReference="0" causality="parameter" variability="fixed"><Boolean start="false"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2"/><Unknown index="3"/></Outputs>
    <InitialUnknowns><Unknown index="2"/><Unknown index="3"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
