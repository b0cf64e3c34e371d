<?xml version="1.0" encoding="UTF-8"?>
<!-- Henzinger's thermostat as a single base component (no network): the constants get
     their values from the configuration's initial condition. Both transitions are urgent
     (asap="true"), so the toolkit's semantics is SpaceEx's. -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="thermostat">
    <param name="T" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="K" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <param name="h" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <location id="1" name="off">
      <invariant>T &gt;= 18</invariant>
      <flow>T' == -K*T</flow>
    </location>
    <location id="2" name="on">
      <invariant>T &lt;= 22</invariant>
      <flow>T' == K*(h - T)</flow>
    </location>
    <transition source="1" target="2" asap="true">
      <label>turn_on</label>
      <guard>T &lt;= 19</guard>
    </transition>
    <transition source="2" target="1" asap="true">
      <label>turn_off</label>
      <guard>T &gt;= 21</guard>
    </transition>
  </component>
</sspaceex>
