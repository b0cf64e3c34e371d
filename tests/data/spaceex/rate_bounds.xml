<?xml version="1.0" encoding="UTF-8"?>
<!-- A tank filled at an uncertain rate (a flow inequality 1 <= level' <= fmax) and drained
     at a known one. Written for the test suite. -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="tank">
    <param name="level" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="fmax" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <location id="1" name="fill">
      <invariant>level &lt;= 10</invariant>
      <flow>level' &gt;= 1 &amp; level' &lt;= fmax</flow>
    </location>
    <location id="2" name="drain">
      <invariant>level &gt;= 0</invariant>
      <flow>level' == -1</flow>
    </location>
    <transition source="1" target="2" asap="true">
      <label>full</label>
      <guard>level &gt;= 10</guard>
    </transition>
    <transition source="2" target="1" asap="true">
      <label>empty</label>
      <guard>level &lt;= 0</guard>
    </transition>
  </component>
  <component id="system">
    <param name="level" type="real" local="false" d1="1" d2="1" dynamics="any" controlled="true" />
    <bind component="tank" as="t">
      <map key="level">level</map>
      <map key="fmax">2</map>
    </bind>
  </component>
</sspaceex>
