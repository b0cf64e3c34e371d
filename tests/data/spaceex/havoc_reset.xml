<?xml version="1.0" encoding="UTF-8"?>
<!-- A timer that restarts anywhere in [0, rmax] (a nondeterministic reset) and counts its
     restarts. Written for the test suite. -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="timer">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="n" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="rmax" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <location id="1" name="run">
      <invariant>x &lt;= 2</invariant>
      <flow>x' == 1 &amp; n' == 0</flow>
    </location>
    <transition source="1" target="1" asap="true">
      <label>restart</label>
      <guard>x &gt;= 2</guard>
      <assignment>0 &lt;= x' &lt;= rmax &amp; n' == n + 1</assignment>
    </transition>
  </component>
  <component id="system">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" controlled="true" />
    <param name="n" type="real" local="false" d1="1" d2="1" dynamics="any" controlled="true" />
    <bind component="timer" as="t">
      <map key="x">x</map>
      <map key="n">n</map>
      <map key="rmax">1</map>
    </bind>
  </component>
</sspaceex>
