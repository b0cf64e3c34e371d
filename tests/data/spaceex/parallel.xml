<?xml version="1.0" encoding="UTF-8"?>
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="m">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="y" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <location id="1" name="a">
      <flow>x' == 1 &amp; y' == 0</flow>
    </location>
    <location id="2" name="b">
      <flow>x' == -1 &amp; y' == 0</flow>
    </location>
    <transition source="1" target="2" asap="true"><guard>x &gt;= 1</guard></transition>
  </component>
  <component id="sys">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="y" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="u" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="w" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <bind component="m" as="first"><map key="x">x</map><map key="y">y</map></bind>
    <bind component="m" as="second"><map key="x">u</map><map key="y">w</map></bind>
  </component>
</sspaceex>
