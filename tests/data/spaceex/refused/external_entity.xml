<?xml version="1.0"?>
<!DOCTYPE sspaceex [
  <!ENTITY secret SYSTEM "secret.txt">
]>
<sspaceex xmlns="http://www-verimag.imag.fr/xml-namespaces/sspaceex" version="0.2" math="SpaceEx">
  <component id="m">
    <note>&secret;</note>
    <param name="x" type="real" local="false" d1="1" d2="1" dynamics="any" />
    <location id="1" name="a"><flow>x' == 1</flow></location>
  </component>
</sspaceex>
