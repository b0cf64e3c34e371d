<?xml version="1.0" encoding="UTF-8"?>
<!-- Written for the toolkit's tests: two heaters of one component type, composed in
     parallel with a counter that synchronises on their "on" labels, and a clock. The
     constant c is 0.1 in one heater and 0.2 in the other (scoped per instance), t is local
     to each heater, _tt starts with an underscore. -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="heater">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="c" type="real" local="false" d1="1" d2="1" dynamics="const" />
    <param name="t" type="real" local="true" d1="1" d2="1" dynamics="any" />
    <param name="on" type="label" local="false" />
    <param name="off" type="label" local="true" />
    <location id="1" name="cool">
      <invariant>x &gt;= 18</invariant>
      <flow>x' == -c*x &amp; t' == 1</flow>
    </location>
    <location id="2" name="heat">
      <invariant>x &lt;= 22</invariant>
      <flow>x' == c*(30 - x) &amp; t' == 1</flow>
    </location>
    <transition source="1" target="2" asap="true">
      <label>on</label><guard>x &lt;= 18</guard><assignment>t := 0</assignment>
    </transition>
    <transition source="2" target="1" asap="true">
      <label>off</label><guard>x &gt;= 22</guard><assignment>t := 0</assignment>
    </transition>
  </component>
  <component id="counter">
    <param name="n" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="a" type="label" local="false" />
    <param name="b" type="label" local="false" />
    <location id="1" name="count"><flow>n' == 0</flow></location>
    <transition source="1" target="1" asap="true">
      <label>a</label><assignment>n := n + 1</assignment>
    </transition>
    <transition source="1" target="1" asap="true">
      <label>b</label><assignment>n := n + 1</assignment>
    </transition>
  </component>
  <component id="clock">
    <param name="_tt" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <location id="1" name="run"><flow>_tt' == 1</flow></location>
  </component>
  <component id="sys">
    <param name="x1" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="x2" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="n" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="_tt" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="on1" type="label" local="false" />
    <param name="on2" type="label" local="false" />
    <bind component="heater" as="h1">
      <map key="x">x1</map><map key="c">0.1</map><map key="on">on1</map>
    </bind>
    <bind component="heater" as="h2">
      <map key="x">x2</map><map key="c">0.2</map><map key="on">on2</map>
    </bind>
    <bind component="counter" as="counter">
      <map key="n">n</map><map key="a">on1</map><map key="b">on2</map>
    </bind>
    <bind component="clock" as="clock"><map key="_tt">_tt</map></bind>
  </component>
</sspaceex>
