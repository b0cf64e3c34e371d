<?xml version="1.0" encoding="UTF-8"?>
<!-- Written for the toolkit's tests: a bouncing ball whose configuration gives an initial
     set (a box, or a polyhedron in the same mode) and a forbidden set. -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="ball">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="v" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="g" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <param name="c" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <location id="1" name="fall">
      <invariant>x &gt;= 0</invariant>
      <flow>x' == v &amp; v' == -g</flow>
    </location>
    <transition source="1" target="1" asap="true">
      <guard>x &lt;= 0 &amp; v &lt; 0</guard><assignment>v := -c*v</assignment>
    </transition>
  </component>
  <component id="sys">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="v" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <bind component="ball" as="ball">
      <map key="x">x</map><map key="v">v</map><map key="g">9.81</map><map key="c">0.75</map>
    </bind>
  </component>
</sspaceex>
