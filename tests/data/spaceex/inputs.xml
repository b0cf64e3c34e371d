<?xml version="1.0" encoding="UTF-8"?>
<!-- Written for the toolkit's tests: a tank filled by an uncontrolled inflow u, which the
     invariant bounds to [0.5, 1.5], drained through a valve when it is full. -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="tank">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="u" type="real" local="false" d1="1" d2="1" dynamics="any" controlled="false" />
    <location id="1" name="fill">
      <invariant>x &lt;= 10 &amp; u &gt;= 0.5 &amp; u &lt;= 1.5</invariant>
      <flow>x' == u - 0.1*x</flow>
    </location>
    <location id="2" name="drain">
      <invariant>x &gt;= 2 &amp; u &gt;= 0.5 &amp; u &lt;= 1.5</invariant>
      <flow>x' == u - 2*x</flow>
    </location>
    <transition source="1" target="2" asap="true"><guard>x &gt;= 6</guard></transition>
    <transition source="2" target="1" asap="true"><guard>x &lt;= 2</guard></transition>
  </component>
</sspaceex>
