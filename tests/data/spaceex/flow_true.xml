<?xml version="1.0" encoding="UTF-8"?>
<!-- A position that moves at a known speed in "drive" and arbitrarily in "drift" (flow
     true: any derivative), which a timer ends. Written for the test suite. -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="cart">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="t" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <location id="1" name="drive">
      <invariant>t &lt;= 1</invariant>
      <flow>x' == 1 &amp; t' == 1</flow>
    </location>
    <location id="2" name="drift">
      <invariant>t &lt;= 2</invariant>
      <flow>true</flow>
    </location>
    <transition source="1" target="2" asap="true"><guard>t &gt;= 1</guard></transition>
  </component>
</sspaceex>
