<?xml version="1.0" encoding="UTF-8"?>
<!-- Written for the toolkit's tests: a network "chain" of two first-order lags joined by
     its own variable m (local="true"), instantiated twice (c1, c2) in series, and a last
     lag that drives the system's own m. Each lag has its own clock "age". Every instance
     of the chain has its own m (c1.m, c2.m), distinct from the system's m; every lag its
     own age (c1.first.age, ..., out.age). The system "one_chain" binds the chain once (c):
     its m is then plainly m, and c.m in locals_nested_once.cfg. -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="lag">
    <param name="u" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="k" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <param name="age" type="real" local="true" d1="1" d2="1" dynamics="any" />
    <location id="1" name="always"><flow>x' == k*(u - x) &amp; age' == 1</flow></location>
  </component>
  <component id="source">
    <param name="s" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <location id="1" name="up"><invariant>s &lt;= 1</invariant><flow>s' == 1</flow></location>
    <location id="2" name="down"><invariant>s &gt;= 0</invariant><flow>s' == -1</flow></location>
    <transition source="1" target="2" asap="true"><guard>s &gt;= 1</guard></transition>
    <transition source="2" target="1" asap="true"><guard>s &lt;= 0</guard></transition>
  </component>
  <component id="chain">
    <param name="u" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="k" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <param name="m" type="real" local="true" d1="1" d2="1" dynamics="any" />
    <bind component="lag" as="first">
      <map key="u">u</map><map key="x">m</map><map key="k">k</map>
    </bind>
    <bind component="lag" as="second">
      <map key="u">m</map><map key="x">x</map><map key="k">k</map>
    </bind>
  </component>
  <component id="sys">
    <param name="s" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="y1" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="y2" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="m" type="real" local="true" d1="1" d2="1" dynamics="any" />
    <param name="k" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <bind component="source" as="src"><map key="s">s</map></bind>
    <bind component="chain" as="c1">
      <map key="u">s</map><map key="x">y1</map><map key="k">k</map>
    </bind>
    <bind component="chain" as="c2">
      <map key="u">y1</map><map key="x">y2</map><map key="k">k</map>
    </bind>
    <bind component="lag" as="out">
      <map key="u">y2</map><map key="x">m</map><map key="k">k</map>
    </bind>
  </component>
  <component id="one_chain">
    <param name="s" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="y" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="k" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <bind component="source" as="src"><map key="s">s</map></bind>
    <bind component="chain" as="c">
      <map key="u">s</map><map key="x">y</map><map key="k">k</map>
    </bind>
  </component>
</sspaceex>
