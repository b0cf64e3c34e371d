<?xml version="1.0" encoding="UTF-8"?>
<!-- A timer with one urgent (asap) and one may transition. -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="timer">
    <param name="t" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <location id="1" name="a">
      <flow>t' == 1</flow>
    </location>
    <location id="2" name="b">
      <flow>t' == 1</flow>
    </location>
    <transition source="1" target="2" asap="true">
      <label>go</label>
      <guard>t &gt;= 1</guard>
      <assignment>t' == 0</assignment>
    </transition>
    <transition source="2" target="1">
      <label>back</label>
      <guard>t &gt;= 2</guard>
      <assignment>t' := 0</assignment>
    </transition>
  </component>
</sspaceex>
