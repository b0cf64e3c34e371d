<?xml version="1.0" encoding="UTF-8"?>
<!-- A network flattened through binds: the system binds a plant network, which binds the
     tank automaton (renaming its level 'z' to 'level' and mapping its constants to
     numbers or to the network's constant 'inflow'), and a clock with one location and no
     transition, composed into every mode. -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="tank">
    <param name="z" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="q" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <param name="leak" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <param name="zmax" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <location id="1" name="filling">
      <invariant>z &lt;= zmax</invariant>
      <flow>z' == q - leak*z</flow>
    </location>
    <location id="2" name="draining">
      <invariant>z &gt;= 0</invariant>
      <flow>z' == -leak*z</flow>
    </location>
    <transition source="1" target="2" asap="true">
      <label>full</label>
      <guard>z &gt;= zmax</guard>
    </transition>
    <transition source="2" target="1" asap="true">
      <label>low</label>
      <guard>z &lt;= 1</guard>
    </transition>
  </component>
  <component id="clock">
    <param name="t" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="horizon" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <location id="1" name="ticking">
      <invariant>t &lt;= horizon</invariant>
      <flow>t' == 1</flow>
    </location>
  </component>
  <component id="plant">
    <param name="level" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="inflow" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <bind component="tank" as="tank1">
      <map key="z">level</map>
      <map key="q">inflow</map>
      <map key="leak">0.5</map>
      <map key="zmax">4</map>
    </bind>
  </component>
  <component id="system">
    <param name="level" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="time" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="inflow" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <bind component="plant" as="plant">
      <map key="level">level</map>
      <map key="inflow">inflow</map>
    </bind>
    <bind component="clock" as="clk">
      <map key="t">time</map>
      <map key="horizon">100</map>
    </bind>
  </component>
</sspaceex>
