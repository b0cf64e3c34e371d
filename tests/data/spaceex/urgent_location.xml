<?xml version="1.0" encoding="UTF-8"?>
<!-- Written for the toolkit's tests: a clock that, every time it reaches 1, passes
     through the urgent location "pick" (flow false: no time passes there), which counts
     the tick and resets the clock. -->
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="ticker">
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <param name="n" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <location id="1" name="wait">
      <invariant>x &lt;= 1</invariant>
      <flow>x' == 1 &amp; n' == 0</flow>
    </location>
    <location id="2" name="pick">
      <flow>false</flow>
    </location>
    <transition source="1" target="2" asap="true"><guard>x &gt;= 1</guard></transition>
    <transition source="2" target="1" asap="true">
      <assignment>x := 0 &amp; n := n + 1</assignment>
    </transition>
  </component>
</sspaceex>
