<?xml version="1.0" encoding="UTF-8"?>
<!-- A heater that may switch anywhere in a band (transitions without asap), with an
     ARCH-style time horizon in its invariants (t <= Tmax). Written for the test suite. -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="heater">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="t" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="Tmax" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <location id="1" name="heat">
      <invariant>x &lt;= 10 &amp; t &lt;= Tmax</invariant>
      <flow>x' == 1 &amp; t' == 1</flow>
    </location>
    <location id="2" name="cool">
      <invariant>x &gt;= 0 &amp; t &lt;= Tmax</invariant>
      <flow>x' == -1 &amp; t' == 1</flow>
    </location>
    <transition source="1" target="2">
      <label>off</label>
      <guard>x &gt;= 8</guard>
    </transition>
    <transition source="2" target="1">
      <label>on</label>
      <guard>x &lt;= 2</guard>
    </transition>
  </component>
  <component id="system">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" controlled="true" />
    <param name="t" type="real" local="false" d1="1" d2="1" dynamics="any" controlled="true" />
    <bind component="heater" as="h">
      <map key="x">x</map>
      <map key="t">t</map>
      <map key="Tmax">20</map>
    </bind>
  </component>
</sspaceex>
