<?xml version="1.0" encoding="UTF-8"?>
<additional>
    <parkingArea id="pa_n0_1_n0_0" lane="n0_1_n0_0_0" startPos="2.2" endPos="22.2" roadsideCapacity="0" friendlyPos="false">
        <space x="28.75" y="8.2" angle="180" width="2.5" length="5" />
        <space x="13.75" y="8.2" angle="180" width="2.5" length="5" />
        <space x="16.25" y="8.2" angle="180" width="2.5" length="5" />
        <space x="21.25" y="8.2" angle="180" width="2.5" length="5" />
        <space x="18.75" y="8.2" angle="180" width="2.5" length="5" />
        <space x="11.25" y="8.2" angle="180" width="2.5" length="5" />
        <space x="23.75" y="8.2" angle="180" width="2.5" length="5" />
        <space x="26.25" y="8.2" angle="180" width="2.5" length="5" />
    </parkingArea>
    <parkingArea id="pa_n0_2_n0_1" lane="n0_2_n0_1_0" startPos="2.2" endPos="22.2" roadsideCapacity="0" friendlyPos="false">
        <space x="56.25" y="8.2" angle="180" width="2.5" length="5" />
        <space x="63.75" y="8.2" angle="180" width="2.5" length="5" />
        <space x="51.25" y="8.2" angle="180" width="2.5" length="5" />
        <space x="66.25" y="8.2" angle="180" width="2.5" length="5" />
        <space x="58.75" y="8.2" angle="180" width="2.5" length="5" />
        <space x="53.75" y="8.2" angle="180" width="2.5" length="5" />
        <space x="68.75" y="8.2" angle="180" width="2.5" length="5" />
        <space x="61.25" y="8.2" angle="180" width="2.5" length="5" />
    </parkingArea>
    <parkingArea id="pa_n0_3_n0_2" lane="n0_3_n0_2_0" startPos="2.2" endPos="22.2" roadsideCapacity="0" friendlyPos="false">
        <space x="101.25" y="8.2" angle="180" width="2.5" length="5" />
        <space x="108.75" y="8.2" angle="180" width="2.5" length="5" />
        <space x="93.75" y="8.2" angle="180" width="2.5" length="5" />
        <space x="96.25" y="8.2" angle="180" width="2.5" length="5" />
        <space x="103.75" y="8.2" angle="180" width="2.5" length="5" />
        <space x="106.25" y="8.2" angle="180" width="2.5" length="5" />
        <space x="98.75" y="8.2" angle="180" width="2.5" length="5" />
        <space x="91.25" y="8.2" angle="180" width="2.5" length="5" />
    </parkingArea>
    <parkingArea id="pa_n1_0_n1_1" lane="n1_0_n1_1_0" startPos="2.2" endPos="22.2" roadsideCapacity="0" friendlyPos="false">
        <space x="16.25" y="13.3" angle="0" width="2.5" length="5" />
        <space x="13.75" y="13.3" angle="0" width="2.5" length="5" />
        <space x="18.75" y="13.3" angle="0" width="2.5" length="5" />
        <space x="23.75" y="13.3" angle="0" width="2.5" length="5" />
        <space x="11.25" y="13.3" angle="0" width="2.5" length="5" />
        <space x="26.25" y="13.3" angle="0" width="2.5" length="5" />
        <space x="21.25" y="13.3" angle="0" width="2.5" length="5" />
        <space x="28.75" y="13.3" angle="0" width="2.5" length="5" />
    </parkingArea>
    <parkingArea id="pa_n1_1_n1_0" lane="n1_1_n1_0_0" startPos="2.2" endPos="22.2" roadsideCapacity="0" friendlyPos="false">
        <space x="23.75" y="29.7" angle="180" width="2.5" length="5" />
        <space x="11.25" y="29.7" angle="180" width="2.5" length="5" />
        <space x="21.25" y="29.7" angle="180" width="2.5" length="5" />
        <space x="18.75" y="29.7" angle="180" width="2.5" length="5" />
        <space x="16.25" y="29.7" angle="180" width="2.5" length="5" />
        <space x="13.75" y="29.7" angle="180" width="2.5" length="5" />
        <space x="26.25" y="29.7" angle="180" width="2.5" length="5" />
        <space x="28.75" y="29.7" angle="180" width="2.5" length="5" />
    </parkingArea>
    <parkingArea id="pa_n1_1_n1_2" lane="n1_1_n1_2_0" startPos="2.2" endPos="22.2" roadsideCapacity="0" friendlyPos="false">
        <space x="53.75" y="13.3" angle="0" width="2.5" length="5" />
        <space x="51.25" y="13.3" angle="0" width="2.5" length="5" />
        <space x="68.75" y="13.3" angle="0" width="2.5" length="5" />
        <space x="61.25" y="13.3" angle="0" width="2.5" length="5" />
        <space x="58.75" y="13.3" angle="0" width="2.5" length="5" />
        <space x="56.25" y="13.3" angle="0" width="2.5" length="5" />
        <space x="66.25" y="13.3" angle="0" width="2.5" length="5" />
        <space x="63.75" y="13.3" angle="0" width="2.5" length="5" />
    </parkingArea>
    <parkingArea id="pa_n1_2_n1_1" lane="n1_2_n1_1_0" startPos="2.2" endPos="22.2" roadsideCapacity="0" friendlyPos="false">
        <space x="53.75" y="29.7" angle="180" width="2.5" length="5" />
        <space x="58.75" y="29.7" angle="180" width="2.5" length="5" />
        <space x="51.25" y="29.7" angle="180" width="2.5" length="5" />
        <space x="61.25" y="29.7" angle="180" width="2.5" length="5" />
        <space x="56.25" y="29.7" angle="180" width="2.5" length="5" />
        <space x="63.75" y="29.7" angle="180" width="2.5" length="5" />
        <space x="68.75" y="29.7" angle="180" width="2.5" length="5" />
        <space x="66.25" y="29.7" angle="180" width="2.5" length="5" />
    </parkingArea>
    <parkingArea id="pa_n1_2_n1_3" lane="n1_2_n1_3_0" startPos="2.2" endPos="22.2" roadsideCapacity="0" friendlyPos="false">
        <space x="96.25" y="13.3" angle="0" width="2.5" length="5" />
        <space x="98.75" y="13.3" angle="0" width="2.5" length="5" />
        <space x="108.75" y="13.3" angle="0" width="2.5" length="5" />
        <space x="91.25" y="13.3" angle="0" width="2.5" length="5" />
        <space x="101.25" y="13.3" angle="0" width="2.5" length="5" />
        <space x="93.75" y="13.3" angle="0" width="2.5" length="5" />
        <space x="103.75" y="13.3" angle="0" width="2.5" length="5" />
        <space x="106.25" y="13.3" angle="0" width="2.5" length="5" />
    </parkingArea>
    <parkingArea id="pa_n1_3_n1_2" lane="n1_3_n1_2_0" startPos="2.2" endPos="22.2" roadsideCapacity="0" friendlyPos="false">
        <space x="96.25" y="29.7" angle="180" width="2.5" length="5" />
        <space x="98.75" y="29.7" angle="180" width="2.5" length="5" />
        <space x="106.25" y="29.7" angle="180" width="2.5" length="5" />
        <space x="93.75" y="29.7" angle="180" width="2.5" length="5" />
        <space x="103.75" y="29.7" angle="180" width="2.5" length="5" />
        <space x="91.25" y="29.7" angle="180" width="2.5" length="5" />
        <space x="101.25" y="29.7" angle="180" width="2.5" length="5" />
        <space x="108.75" y="29.7" angle="180" width="2.5" length="5" />
    </parkingArea>
    <parkingArea id="pa_n2_0_n2_1" lane="n2_0_n2_1_0" startPos="2.2" endPos="22.2" roadsideCapacity="0" friendlyPos="false">
        <space x="23.75" y="34.8" angle="0" width="2.5" length="5" />
        <space x="11.25" y="34.8" angle="0" width="2.5" length="5" />
        <space x="18.75" y="34.8" angle="0" width="2.5" length="5" />
        <space x="28.75" y="34.8" angle="0" width="2.5" length="5" />
        <space x="21.25" y="34.8" angle="0" width="2.5" length="5" />
        <space x="26.25" y="34.8" angle="0" width="2.5" length="5" />
        <space x="16.25" y="34.8" angle="0" width="2.5" length="5" />
        <space x="13.75" y="34.8" angle="0" width="2.5" length="5" />
    </parkingArea>
    <parkingArea id="pa_n2_1_n2_0" lane="n2_1_n2_0_0" startPos="2.2" endPos="22.2" roadsideCapacity="0" friendlyPos="false">
        <space x="18.75" y="51.2" angle="180" width="2.5" length="5" />
        <space x="21.25" y="51.2" angle="180" width="2.5" length="5" />
        <space x="13.75" y="51.2" angle="180" width="2.5" length="5" />
        <space x="23.75" y="51.2" angle="180" width="2.5" length="5" />
        <space x="26.25" y="51.2" angle="180" width="2.5" length="5" />
        <space x="11.25" y="51.2" angle="180" width="2.5" length="5" />
        <space x="16.25" y="51.2" angle="180" width="2.5" length="5" />
        <space x="28.75" y="51.2" angle="180" width="2.5" length="5" />
    </parkingArea>
    <parkingArea id="pa_n2_1_n2_2" lane="n2_1_n2_2_0" startPos="2.2" endPos="22.2" roadsideCapacity="0" friendlyPos="false">
        <space x="66.25" y="34.8" angle="0" width="2.5" length="5" />
        <space x="51.25" y="34.8" angle="0" width="2.5" length="5" />
        <space x="63.75" y="34.8" angle="0" width="2.5" length="5" />
        <space x="68.75" y="34.8" angle="0" width="2.5" length="5" />
        <space x="53.75" y="34.8" angle="0" width="2.5" length="5" />
        <space x="58.75" y="34.8" angle="0" width="2.5" length="5" />
        <space x="61.25" y="34.8" angle="0" width="2.5" length="5" />
        <space x="56.25" y="34.8" angle="0" width="2.5" length="5" />
    </parkingArea>
    <parkingArea id="pa_n2_2_n2_1" lane="n2_2_n2_1_0" startPos="2.2" endPos="22.2" roadsideCapacity="0" friendlyPos="false">
        <space x="66.25" y="51.2" angle="180" width="2.5" length="5" />
        <space x="58.75" y="51.2" angle="180" width="2.5" length="5" />
        <space x="51.25" y="51.2" angle="180" width="2.5" length="5" />
        <space x="61.25" y="51.2" angle="180" width="2.5" length="5" />
        <space x="56.25" y="51.2" angle="180" width="2.5" length="5" />
        <space x="63.75" y="51.2" angle="180" width="2.5" length="5" />
        <space x="53.75" y="51.2" angle="180" width="2.5" length="5" />
        <space x="68.75" y="51.2" angle="180" width="2.5" length="5" />
    </parkingArea>
    <parkingArea id="pa_n2_2_n2_3" lane="n2_2_n2_3_0" startPos="2.2" endPos="22.2" roadsideCapacity="0" friendlyPos="false">
        <space x="106.25" y="34.8" angle="0" width="2.5" length="5" />
        <space x="96.25" y="34.8" angle="0" width="2.5" length="5" />
        <space x="101.25" y="34.8" angle="0" width="2.5" length="5" />
        <space x="98.75" y="34.8" angle="0" width="2.5" length="5" />
        <space x="91.25" y="34.8" angle="0" width="2.5" length="5" />
        <space x="108.75" y="34.8" angle="0" width="2.5" length="5" />
        <space x="93.75" y="34.8" angle="0" width="2.5" length="5" />
        <space x="103.75" y="34.8" angle="0" width="2.5" length="5" />
    </parkingArea>
    <parkingArea id="pa_n2_3_n2_2" lane="n2_3_n2_2_0" startPos="2.2" endPos="22.2" roadsideCapacity="0" friendlyPos="false">
        <space x="96.25" y="51.2" angle="180" width="2.5" length="5" />
        <space x="91.25" y="51.2" angle="180" width="2.5" length="5" />
        <space x="98.75" y="51.2" angle="180" width="2.5" length="5" />
        <space x="108.75" y="51.2" angle="180" width="2.5" length="5" />
        <space x="103.75" y="51.2" angle="180" width="2.5" length="5" />
        <space x="106.25" y="51.2" angle="180" width="2.5" length="5" />
        <space x="93.75" y="51.2" angle="180" width="2.5" length="5" />
        <space x="101.25" y="51.2" angle="180" width="2.5" length="5" />
    </parkingArea>
    <parkingArea id="pa_n3_0_n3_1" lane="n3_0_n3_1_0" startPos="2.2" endPos="22.2" roadsideCapacity="0" friendlyPos="false">
        <space x="18.75" y="56.3" angle="0" width="2.5" length="5" />
        <space x="23.75" y="56.3" angle="0" width="2.5" length="5" />
        <space x="26.25" y="56.3" angle="0" width="2.5" length="5" />
        <space x="13.75" y="56.3" angle="0" width="2.5" length="5" />
        <space x="28.75" y="56.3" angle="0" width="2.5" length="5" />
        <space x="16.25" y="56.3" angle="0" width="2.5" length="5" />
        <space x="11.25" y="56.3" angle="0" width="2.5" length="5" />
        <space x="21.25" y="56.3" angle="0" width="2.5" length="5" />
    </parkingArea>
    <parkingArea id="pa_n3_1_n3_2" lane="n3_1_n3_2_0" startPos="2.2" endPos="22.2" roadsideCapacity="0" friendlyPos="false">
        <space x="51.25" y="56.3" angle="0" width="2.5" length="5" />
        <space x="53.75" y="56.3" angle="0" width="2.5" length="5" />
        <space x="66.25" y="56.3" angle="0" width="2.5" length="5" />
        <space x="58.75" y="56.3" angle="0" width="2.5" length="5" />
        <space x="56.25" y="56.3" angle="0" width="2.5" length="5" />
        <space x="68.75" y="56.3" angle="0" width="2.5" length="5" />
        <space x="61.25" y="56.3" angle="0" width="2.5" length="5" />
        <space x="63.75" y="56.3" angle="0" width="2.5" length="5" />
    </parkingArea>
    <parkingArea id="pa_n3_2_n3_3" lane="n3_2_n3_3_0" startPos="2.2" endPos="22.2" roadsideCapacity="0" friendlyPos="false">
        <space x="96.25" y="56.3" angle="0" width="2.5" length="5" />
        <space x="103.75" y="56.3" angle="0" width="2.5" length="5" />
        <space x="108.75" y="56.3" angle="0" width="2.5" length="5" />
        <space x="93.75" y="56.3" angle="0" width="2.5" length="5" />
        <space x="98.75" y="56.3" angle="0" width="2.5" length="5" />
        <space x="91.25" y="56.3" angle="0" width="2.5" length="5" />
        <space x="101.25" y="56.3" angle="0" width="2.5" length="5" />
        <space x="106.25" y="56.3" angle="0" width="2.5" length="5" />
    </parkingArea>
</additional>
