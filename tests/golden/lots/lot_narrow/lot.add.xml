<?xml version="1.0" encoding="UTF-8"?>
<additional>
    <parkingArea id="pa_n0_1_n0_0" lane="n0_1_n0_0_0" startPos="3.8" endPos="20.6" roadsideCapacity="0" friendlyPos="false">
        <space x="12.65" y="8.2" angle="180" width="2.1" length="5" />
        <space x="21.05" y="8.2" angle="180" width="2.1" length="5" />
        <space x="18.95" y="8.2" angle="180" width="2.1" length="5" />
        <space x="14.75" y="8.2" angle="180" width="2.1" length="5" />
        <space x="16.85" y="8.2" angle="180" width="2.1" length="5" />
        <space x="23.15" y="8.2" angle="180" width="2.1" length="5" />
        <space x="27.35" y="8.2" angle="180" width="2.1" length="5" />
        <space x="25.25" y="8.2" angle="180" width="2.1" length="5" />
    </parkingArea>
    <parkingArea id="pa_n0_2_n0_1" lane="n0_2_n0_1_0" startPos="3.8" endPos="20.6" roadsideCapacity="0" friendlyPos="false">
        <space x="61.05" y="8.2" angle="180" width="2.1" length="5" />
        <space x="65.25" y="8.2" angle="180" width="2.1" length="5" />
        <space x="52.65" y="8.2" angle="180" width="2.1" length="5" />
        <space x="56.85" y="8.2" angle="180" width="2.1" length="5" />
        <space x="54.75" y="8.2" angle="180" width="2.1" length="5" />
        <space x="58.95" y="8.2" angle="180" width="2.1" length="5" />
        <space x="63.15" y="8.2" angle="180" width="2.1" length="5" />
        <space x="67.35" y="8.2" angle="180" width="2.1" length="5" />
    </parkingArea>
    <parkingArea id="pa_n1_0_n1_1" lane="n1_0_n1_1_0" startPos="3.8" endPos="20.6" roadsideCapacity="0" friendlyPos="false">
        <space x="27.35" y="13.3" angle="0" width="2.1" length="5" />
        <space x="12.65" y="13.3" angle="0" width="2.1" length="5" />
        <space x="18.95" y="13.3" angle="0" width="2.1" length="5" />
        <space x="21.05" y="13.3" angle="0" width="2.1" length="5" />
        <space x="25.25" y="13.3" angle="0" width="2.1" length="5" />
        <space x="14.75" y="13.3" angle="0" width="2.1" length="5" />
        <space x="23.15" y="13.3" angle="0" width="2.1" length="5" />
        <space x="16.85" y="13.3" angle="0" width="2.1" length="5" />
    </parkingArea>
    <parkingArea id="pa_n1_1_n1_0" lane="n1_1_n1_0_0" startPos="3.8" endPos="20.6" roadsideCapacity="0" friendlyPos="false">
        <space x="25.25" y="29.7" angle="180" width="2.1" length="5" />
        <space x="12.65" y="29.7" angle="180" width="2.1" length="5" />
        <space x="14.75" y="29.7" angle="180" width="2.1" length="5" />
        <space x="23.15" y="29.7" angle="180" width="2.1" length="5" />
        <space x="21.05" y="29.7" angle="180" width="2.1" length="5" />
        <space x="18.95" y="29.7" angle="180" width="2.1" length="5" />
        <space x="16.85" y="29.7" angle="180" width="2.1" length="5" />
        <space x="27.35" y="29.7" angle="180" width="2.1" length="5" />
    </parkingArea>
    <parkingArea id="pa_n1_1_n1_2" lane="n1_1_n1_2_0" startPos="3.8" endPos="20.6" roadsideCapacity="0" friendlyPos="false">
        <space x="56.85" y="13.3" angle="0" width="2.1" length="5" />
        <space x="58.95" y="13.3" angle="0" width="2.1" length="5" />
        <space x="63.15" y="13.3" angle="0" width="2.1" length="5" />
        <space x="65.25" y="13.3" angle="0" width="2.1" length="5" />
        <space x="61.05" y="13.3" angle="0" width="2.1" length="5" />
        <space x="52.65" y="13.3" angle="0" width="2.1" length="5" />
        <space x="67.35" y="13.3" angle="0" width="2.1" length="5" />
        <space x="54.75" y="13.3" angle="0" width="2.1" length="5" />
    </parkingArea>
    <parkingArea id="pa_n1_2_n1_1" lane="n1_2_n1_1_0" startPos="3.8" endPos="20.6" roadsideCapacity="0" friendlyPos="false">
        <space x="63.15" y="29.7" angle="180" width="2.1" length="5" />
        <space x="52.65" y="29.7" angle="180" width="2.1" length="5" />
        <space x="54.75" y="29.7" angle="180" width="2.1" length="5" />
        <space x="58.95" y="29.7" angle="180" width="2.1" length="5" />
        <space x="65.25" y="29.7" angle="180" width="2.1" length="5" />
        <space x="67.35" y="29.7" angle="180" width="2.1" length="5" />
        <space x="61.05" y="29.7" angle="180" width="2.1" length="5" />
        <space x="56.85" y="29.7" angle="180" width="2.1" length="5" />
    </parkingArea>
    <parkingArea id="pa_n2_0_n2_1" lane="n2_0_n2_1_0" startPos="3.8" endPos="20.6" roadsideCapacity="0" friendlyPos="false">
        <space x="12.65" y="34.8" angle="0" width="2.1" length="5" />
        <space x="14.75" y="34.8" angle="0" width="2.1" length="5" />
        <space x="23.15" y="34.8" angle="0" width="2.1" length="5" />
        <space x="16.85" y="34.8" angle="0" width="2.1" length="5" />
        <space x="25.25" y="34.8" angle="0" width="2.1" length="5" />
        <space x="27.35" y="34.8" angle="0" width="2.1" length="5" />
        <space x="18.95" y="34.8" angle="0" width="2.1" length="5" />
        <space x="21.05" y="34.8" angle="0" width="2.1" length="5" />
    </parkingArea>
    <parkingArea id="pa_n2_1_n2_2" lane="n2_1_n2_2_0" startPos="3.8" endPos="20.6" roadsideCapacity="0" friendlyPos="false">
        <space x="56.85" y="34.8" angle="0" width="2.1" length="5" />
        <space x="52.65" y="34.8" angle="0" width="2.1" length="5" />
        <space x="65.25" y="34.8" angle="0" width="2.1" length="5" />
        <space x="54.75" y="34.8" angle="0" width="2.1" length="5" />
        <space x="67.35" y="34.8" angle="0" width="2.1" length="5" />
        <space x="63.15" y="34.8" angle="0" width="2.1" length="5" />
        <space x="58.95" y="34.8" angle="0" width="2.1" length="5" />
        <space x="61.05" y="34.8" angle="0" width="2.1" length="5" />
    </parkingArea>
</additional>
