<?xml version="1.0" encoding="UTF-8"?>
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="m">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="y" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <location id="1" name="a">
      <flow>x' == 1 &amp; y' == 0</flow>
    </location>
    <transition source="1" target="1" asap="true">
      <guard>x &gt;= 1</guard>
      <assignment>x' == 0 &amp; x' + y' &lt;= 1</assignment>
    </transition>
  </component>
</sspaceex>
