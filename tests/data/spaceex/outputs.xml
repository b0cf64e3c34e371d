<?xml version="1.0" encoding="UTF-8"?>
<!-- A plant with an output y defined by the invariant (y == 2*x + v), as HyST writes outputs. Written for the test suite. -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="plant">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="v" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="y" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <location id="1" name="move">
      <invariant>y == 2*x + v &amp; x &lt;= 10</invariant>
      <flow>x' == v &amp; v' == -0.5*v</flow>
    </location>
  </component>
</sspaceex>
