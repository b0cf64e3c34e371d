<?xml version="1.0" encoding="UTF-8"?>
<!-- A tank that drains at a rate c known only to lie in a range (the cfg gives the range,
     as HyST's const_range does). Written for the test suite. -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="tank">
    <param name="h" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="c" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <location id="1" name="drain">
      <invariant>h &gt;= 0</invariant>
      <flow>h' == -c</flow>
    </location>
    <location id="2" name="empty">
      <flow>h' == 0</flow>
    </location>
    <transition source="1" target="2" asap="true">
      <label>dry</label>
      <guard>h &lt;= 0</guard>
    </transition>
  </component>
</sspaceex>
