<?xml version="1.0" encoding="UTF-8"?>
<!-- y has a flow in location b and none in a: SpaceEx leaves its rate free there. Written for the test suite. -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="m">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="y" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <location id="1" name="a">
      <flow>x' == 1</flow>
    </location>
    <location id="2" name="b">
      <flow>x' == 1 &amp; y' == 0</flow>
    </location>
  </component>
</sspaceex>
