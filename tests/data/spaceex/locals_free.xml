<?xml version="1.0" encoding="UTF-8"?>
<!-- Written for the toolkit's tests: a component with its own variable "own"
     (local="true") bound twice, and a system whose y is its own; the configuration
     constrains only x, so y and both copies of own may start anywhere. -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="part">
    <param name="v" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="own" type="real" local="true" d1="1" d2="1" dynamics="any" />
    <location id="1" name="one"><flow>v' == 1 &amp; own' == -own</flow></location>
  </component>
  <component id="sys">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="y" type="real" local="true" d1="1" d2="1" dynamics="any" />
    <bind component="part" as="a"><map key="v">x</map></bind>
    <bind component="part" as="b"><map key="v">y</map></bind>
  </component>
</sspaceex>
