<?xml version="1.0" encoding="UTF-8"?>
<!-- A bouncing ball written the way SpaceEx's model editor and HyST write models:
     a template component and a network that binds it with the constants' values.
     The transition is not urgent (no asap attribute), as in most SpaceEx examples. -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="ball_template">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="v" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="g" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <param name="c" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <param name="hop" type="label" local="false" />
    <location id="1" name="freefall" x="210.0" y="120.0" width="140.0" height="70.0">
      <note>the ball in the air</note>
      <invariant>x &gt;= 0</invariant>
      <flow>x' == v &amp; v' == -g</flow>
    </location>
    <transition source="1" target="1">
      <label>hop</label>
      <guard>x &lt;= 0 &amp;&amp; v &lt; 0</guard>
      <assignment>v := -c*v</assignment>
      <labelposition x="-40.0" y="-60.0" />
    </transition>
  </component>
  <component id="system">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" controlled="true" />
    <param name="v" type="real" local="false" d1="1" d2="1" dynamics="any" controlled="true" />
    <param name="hop" type="label" local="false" />
    <bind component="ball_template" as="ball" x="300.0" y="200.0">
      <map key="x">x</map>
      <map key="v">v</map>
      <map key="g">9.81</map>
      <map key="c">0.75</map>
      <map key="hop">hop</map>
    </bind>
  </component>
</sspaceex>
