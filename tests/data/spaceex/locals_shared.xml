<?xml version="1.0" encoding="UTF-8"?>
<!-- Written for the toolkit's tests: the automaton "pulse" has its own clock t
     (local="true"), and the network's shared clock t, which the component "clock" drives,
     is another variable. The pulse is bound first, so its local t meets the shared name
     before the shared one appears: the local one yields (pulse_t, pulse.t in the cfg). -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="pulse">
    <param name="t" type="real" local="true" d1="1" d2="1" dynamics="any" />
    <param name="w" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <location id="1" name="on">
      <invariant>t &lt;= w</invariant>
      <flow>t' == 1</flow>
    </location>
    <location id="2" name="off">
      <invariant>t &lt;= 2*w</invariant>
      <flow>t' == 2</flow>
    </location>
    <transition source="1" target="2" asap="true">
      <guard>t &gt;= w</guard><assignment>t := 0</assignment>
    </transition>
    <transition source="2" target="1" asap="true">
      <guard>t &gt;= 2*w</guard><assignment>t := 0</assignment>
    </transition>
  </component>
  <component id="clock">
    <param name="t" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <location id="1" name="run"><flow>t' == 1</flow></location>
  </component>
  <component id="sys">
    <param name="t" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <bind component="pulse" as="pulse"><map key="w">1.5</map></bind>
    <bind component="clock" as="clock"><map key="t">t</map></bind>
  </component>
</sspaceex>
