<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-17T09:15:42.715332+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="/work/wt/core/tests/golden/lots/lot_narrow/lot.nod.xml"/>
        <edge-files value="/work/wt/core/tests/golden/lots/lot_narrow/lot.edg.xml"/>
        <type-files value="/work/wt/core/tests/golden/lots/lot_narrow/lot.typ.xml"/>
    </input>

    <output>
        <output-file value="/work/wt/core/tests/golden/lots/lot_narrow/lot.net.xml"/>
    </output>

    <processing>
        <offset.disable-normalization value="true"/>
    </processing>

    <junctions>
        <no-turnarounds.except-deadend value="true"/>
    </junctions>

    <report>
        <no-warnings value="false"/>
    </report>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="-40.00,0.00,80.00,43.00" origBoundary="-40.00,-3.20,83.20,46.20" projParameter="!"/>

    <type id="aisle" priority="1" numLanes="1" speed="4.17" width="3.20"/>
    <type id="cross" priority="1" numLanes="1" speed="4.17" width="3.20"/>
    <type id="entry" priority="2" numLanes="1" speed="4.17" width="3.20"/>
    <type id="perimeter" priority="2" numLanes="1" speed="4.17" width="3.20"/>

    <edge id=":entry_0" function="internal">
        <lane id=":entry_0_0" index="0" speed="3.65" length="4.67" width="3.20" shape="-40.00,23.10 -41.20,22.30 -41.60,21.50 -41.20,20.70 -40.00,19.90"/>
    </edge>
    <edge id=":n0_0_0" function="internal">
        <lane id=":n0_0_0_0" index="0" speed="4.17" length="15.16" width="3.20" shape="-1.60,7.80 -1.01,3.69 0.75,0.75 3.69,-1.01 7.80,-1.60"/>
    </edge>
    <edge id=":n0_0_1" function="internal">
        <lane id=":n0_0_1_0" index="0" speed="4.17" length="10.00" width="3.20" shape="7.80,1.60 5.09,1.99 3.15,3.15 1.99,5.09 1.60,7.80"/>
    </edge>
    <edge id=":n0_1_0" function="internal">
        <lane id=":n0_1_0_0" index="0" speed="4.17" length="10.00" width="3.20" shape="38.40,7.80 38.01,5.09 36.85,3.15 34.91,1.99 32.20,1.60"/>
    </edge>
    <edge id=":n0_1_1" function="internal">
        <lane id=":n0_1_1_0" index="0" speed="4.17" length="15.16" width="3.20" shape="38.40,7.80 38.99,3.69 40.75,0.75 43.69,-1.01 47.80,-1.60"/>
    </edge>
    <edge id=":n0_1_2" function="internal">
        <lane id=":n0_1_2_0" index="0" speed="4.17" length="10.00" width="3.20" shape="47.80,1.60 45.09,1.99 43.15,3.15 41.99,5.09 41.60,7.80"/>
    </edge>
    <edge id=":n0_1_3" function="internal">
        <lane id=":n0_1_3_0" index="0" speed="4.17" length="15.60" width="3.20" shape="47.80,1.60 32.20,1.60"/>
    </edge>
    <edge id=":n0_1_4" function="internal">
        <lane id=":n0_1_4_0" index="0" speed="4.17" length="15.60" width="3.20" shape="32.20,-1.60 47.80,-1.60"/>
    </edge>
    <edge id=":n0_1_5" function="internal">
        <lane id=":n0_1_5_0" index="0" speed="4.17" length="4.26" width="3.20" shape="32.20,-1.60 36.31,-1.01 36.40,-0.96"/>
    </edge>
    <edge id=":n0_1_6" function="internal">
        <lane id=":n0_1_6_0" index="0" speed="4.17" length="10.90" width="3.20" shape="36.40,-0.96 39.25,0.75 41.01,3.69 41.60,7.80"/>
    </edge>
    <edge id=":n0_2_0" function="internal">
        <lane id=":n0_2_0_0" index="0" speed="4.17" length="10.00" width="3.20" shape="78.40,7.80 78.01,5.09 76.85,3.15 74.91,1.99 72.20,1.60"/>
    </edge>
    <edge id=":n0_2_1" function="internal">
        <lane id=":n0_2_1_0" index="0" speed="4.17" length="15.16" width="3.20" shape="72.20,-1.60 76.31,-1.01 79.25,0.75 81.01,3.69 81.60,7.80"/>
    </edge>
    <edge id=":n1_0_0" function="internal">
        <lane id=":n1_0_0_0" index="0" speed="4.17" length="10.00" width="3.20" shape="-1.60,29.30 -1.99,26.59 -3.15,24.65 -5.09,23.49 -7.80,23.10"/>
    </edge>
    <edge id=":n1_0_1" function="internal">
        <lane id=":n1_0_1_0" index="0" speed="4.17" length="15.60" width="3.20" shape="-1.60,29.30 -1.60,13.70"/>
    </edge>
    <edge id=":n1_0_2" function="internal">
        <lane id=":n1_0_2_0" index="0" speed="4.17" length="4.26" width="3.20" shape="-1.60,29.30 -1.01,25.19 -0.96,25.10"/>
    </edge>
    <edge id=":n1_0_12" function="internal">
        <lane id=":n1_0_12_0" index="0" speed="4.17" length="10.90" width="3.20" shape="-0.96,25.10 0.75,22.25 3.69,20.49 7.80,19.90"/>
    </edge>
    <edge id=":n1_0_3" function="internal">
        <lane id=":n1_0_3_0" index="0" speed="4.17" length="10.00" width="3.20" shape="7.80,23.10 5.09,23.49 3.15,24.65 1.99,26.59 1.60,29.30"/>
    </edge>
    <edge id=":n1_0_4" function="internal">
        <lane id=":n1_0_4_0" index="0" speed="4.17" length="15.60" width="3.20" shape="7.80,23.10 -7.80,23.10"/>
    </edge>
    <edge id=":n1_0_5" function="internal">
        <lane id=":n1_0_5_0" index="0" speed="4.17" length="15.16" width="3.20" shape="7.80,23.10 3.69,22.51 0.75,20.75 -1.01,17.81 -1.60,13.70"/>
    </edge>
    <edge id=":n1_0_6" function="internal">
        <lane id=":n1_0_6_0" index="0" speed="4.17" length="10.00" width="3.20" shape="1.60,13.70 1.99,16.41 3.15,18.35 5.09,19.51 7.80,19.90"/>
    </edge>
    <edge id=":n1_0_7" function="internal">
        <lane id=":n1_0_7_0" index="0" speed="4.17" length="15.60" width="3.20" shape="1.60,13.70 1.60,29.30"/>
    </edge>
    <edge id=":n1_0_8" function="internal">
        <lane id=":n1_0_8_0" index="0" speed="4.17" length="4.26" width="3.20" shape="1.60,13.70 1.01,17.81 0.96,17.90"/>
    </edge>
    <edge id=":n1_0_13" function="internal">
        <lane id=":n1_0_13_0" index="0" speed="4.17" length="10.90" width="3.20" shape="0.96,17.90 -0.75,20.75 -3.69,22.51 -7.80,23.10"/>
    </edge>
    <edge id=":n1_0_9" function="internal">
        <lane id=":n1_0_9_0" index="0" speed="4.17" length="10.00" width="3.20" shape="-7.80,19.90 -5.09,19.51 -3.15,18.35 -1.99,16.41 -1.60,13.70"/>
    </edge>
    <edge id=":n1_0_10" function="internal">
        <lane id=":n1_0_10_0" index="0" speed="4.17" length="15.60" width="3.20" shape="-7.80,19.90 7.80,19.90"/>
    </edge>
    <edge id=":n1_0_11" function="internal">
        <lane id=":n1_0_11_0" index="0" speed="4.17" length="15.16" width="3.20" shape="-7.80,19.90 -3.69,20.49 -0.75,22.25 1.01,25.19 1.60,29.30"/>
    </edge>
    <edge id=":n1_1_0" function="internal">
        <lane id=":n1_1_0_0" index="0" speed="4.17" length="10.00" width="3.20" shape="38.40,29.30 38.01,26.59 36.85,24.65 34.91,23.49 32.20,23.10"/>
    </edge>
    <edge id=":n1_1_1" function="internal">
        <lane id=":n1_1_1_0" index="0" speed="4.17" length="15.60" width="3.20" shape="38.40,29.30 38.40,13.70"/>
    </edge>
    <edge id=":n1_1_2" function="internal">
        <lane id=":n1_1_2_0" index="0" speed="4.17" length="4.26" width="3.20" shape="38.40,29.30 38.99,25.19 39.04,25.10"/>
    </edge>
    <edge id=":n1_1_12" function="internal">
        <lane id=":n1_1_12_0" index="0" speed="4.17" length="10.90" width="3.20" shape="39.04,25.10 40.75,22.25 43.69,20.49 47.80,19.90"/>
    </edge>
    <edge id=":n1_1_3" function="internal">
        <lane id=":n1_1_3_0" index="0" speed="4.17" length="10.00" width="3.20" shape="47.80,23.10 45.09,23.49 43.15,24.65 41.99,26.59 41.60,29.30"/>
    </edge>
    <edge id=":n1_1_4" function="internal">
        <lane id=":n1_1_4_0" index="0" speed="4.17" length="15.60" width="3.20" shape="47.80,23.10 32.20,23.10"/>
    </edge>
    <edge id=":n1_1_5" function="internal">
        <lane id=":n1_1_5_0" index="0" speed="4.17" length="15.16" width="3.20" shape="47.80,23.10 43.69,22.51 40.75,20.75 38.99,17.81 38.40,13.70"/>
    </edge>
    <edge id=":n1_1_6" function="internal">
        <lane id=":n1_1_6_0" index="0" speed="4.17" length="10.00" width="3.20" shape="41.60,13.70 41.99,16.41 43.15,18.35 45.09,19.51 47.80,19.90"/>
    </edge>
    <edge id=":n1_1_7" function="internal">
        <lane id=":n1_1_7_0" index="0" speed="4.17" length="15.60" width="3.20" shape="41.60,13.70 41.60,29.30"/>
    </edge>
    <edge id=":n1_1_8" function="internal">
        <lane id=":n1_1_8_0" index="0" speed="4.17" length="4.26" width="3.20" shape="41.60,13.70 41.01,17.81 40.96,17.90"/>
    </edge>
    <edge id=":n1_1_13" function="internal">
        <lane id=":n1_1_13_0" index="0" speed="4.17" length="10.90" width="3.20" shape="40.96,17.90 39.25,20.75 36.31,22.51 32.20,23.10"/>
    </edge>
    <edge id=":n1_1_9" function="internal">
        <lane id=":n1_1_9_0" index="0" speed="4.17" length="10.00" width="3.20" shape="32.20,19.90 34.91,19.51 36.85,18.35 38.01,16.41 38.40,13.70"/>
    </edge>
    <edge id=":n1_1_10" function="internal">
        <lane id=":n1_1_10_0" index="0" speed="4.17" length="15.60" width="3.20" shape="32.20,19.90 47.80,19.90"/>
    </edge>
    <edge id=":n1_1_11" function="internal">
        <lane id=":n1_1_11_0" index="0" speed="4.17" length="15.16" width="3.20" shape="32.20,19.90 36.31,20.49 39.25,22.25 41.01,25.19 41.60,29.30"/>
    </edge>
    <edge id=":n1_2_0" function="internal">
        <lane id=":n1_2_0_0" index="0" speed="4.17" length="10.00" width="3.20" shape="78.40,29.30 78.01,26.59 76.85,24.65 74.91,23.49 72.20,23.10"/>
    </edge>
    <edge id=":n1_2_1" function="internal">
        <lane id=":n1_2_1_0" index="0" speed="4.17" length="15.60" width="3.20" shape="78.40,29.30 78.40,13.70"/>
    </edge>
    <edge id=":n1_2_2" function="internal">
        <lane id=":n1_2_2_0" index="0" speed="4.17" length="15.60" width="3.20" shape="81.60,13.70 81.60,29.30"/>
    </edge>
    <edge id=":n1_2_3" function="internal">
        <lane id=":n1_2_3_0" index="0" speed="4.17" length="4.26" width="3.20" shape="81.60,13.70 81.01,17.81 80.96,17.90"/>
    </edge>
    <edge id=":n1_2_6" function="internal">
        <lane id=":n1_2_6_0" index="0" speed="4.17" length="10.90" width="3.20" shape="80.96,17.90 79.25,20.75 76.31,22.51 72.20,23.10"/>
    </edge>
    <edge id=":n1_2_4" function="internal">
        <lane id=":n1_2_4_0" index="0" speed="4.17" length="10.00" width="3.20" shape="72.20,19.90 74.91,19.51 76.85,18.35 78.01,16.41 78.40,13.70"/>
    </edge>
    <edge id=":n1_2_5" function="internal">
        <lane id=":n1_2_5_0" index="0" speed="4.17" length="15.16" width="3.20" shape="72.20,19.90 76.31,20.49 79.25,22.25 81.01,25.19 81.60,29.30"/>
    </edge>
    <edge id=":n2_0_0" function="internal">
        <lane id=":n2_0_0_0" index="0" speed="4.17" length="15.16" width="3.20" shape="7.80,44.60 3.69,44.01 0.75,42.25 -1.01,39.31 -1.60,35.20"/>
    </edge>
    <edge id=":n2_0_1" function="internal">
        <lane id=":n2_0_1_0" index="0" speed="4.17" length="10.00" width="3.20" shape="1.60,35.20 1.99,37.91 3.15,39.85 5.09,41.01 7.80,41.40"/>
    </edge>
    <edge id=":n2_1_0" function="internal">
        <lane id=":n2_1_0_0" index="0" speed="4.17" length="15.60" width="3.20" shape="47.80,44.60 32.20,44.60"/>
    </edge>
    <edge id=":n2_1_1" function="internal">
        <lane id=":n2_1_1_0" index="0" speed="4.17" length="4.26" width="3.20" shape="47.80,44.60 43.69,44.01 43.60,43.96"/>
    </edge>
    <edge id=":n2_1_6" function="internal">
        <lane id=":n2_1_6_0" index="0" speed="4.17" length="10.90" width="3.20" shape="43.60,43.96 40.75,42.25 38.99,39.31 38.40,35.20"/>
    </edge>
    <edge id=":n2_1_2" function="internal">
        <lane id=":n2_1_2_0" index="0" speed="4.17" length="10.00" width="3.20" shape="41.60,35.20 41.99,37.91 43.15,39.85 45.09,41.01 47.80,41.40"/>
    </edge>
    <edge id=":n2_1_3" function="internal">
        <lane id=":n2_1_3_0" index="0" speed="4.17" length="15.16" width="3.20" shape="41.60,35.20 41.01,39.31 39.25,42.25 36.31,44.01 32.20,44.60"/>
    </edge>
    <edge id=":n2_1_4" function="internal">
        <lane id=":n2_1_4_0" index="0" speed="4.17" length="10.00" width="3.20" shape="32.20,41.40 34.91,41.01 36.85,39.85 38.01,37.91 38.40,35.20"/>
    </edge>
    <edge id=":n2_1_5" function="internal">
        <lane id=":n2_1_5_0" index="0" speed="4.17" length="15.60" width="3.20" shape="32.20,41.40 47.80,41.40"/>
    </edge>
    <edge id=":n2_2_0" function="internal">
        <lane id=":n2_2_0_0" index="0" speed="4.17" length="15.16" width="3.20" shape="81.60,35.20 81.01,39.31 79.25,42.25 76.31,44.01 72.20,44.60"/>
    </edge>
    <edge id=":n2_2_1" function="internal">
        <lane id=":n2_2_1_0" index="0" speed="4.17" length="10.00" width="3.20" shape="72.20,41.40 74.91,41.01 76.85,39.85 78.01,37.91 78.40,35.20"/>
    </edge>

    <edge id="entry_n1_0" from="entry" to="n1_0" priority="2" type="entry">
        <lane id="entry_n1_0_0" index="0" speed="4.17" length="32.20" width="3.20" shape="-40.00,19.90 -7.80,19.90"/>
    </edge>
    <edge id="n0_0_n0_1" from="n0_0" to="n0_1" priority="2" type="perimeter">
        <lane id="n0_0_n0_1_0" index="0" speed="4.17" length="24.40" width="3.20" shape="7.80,-1.60 32.20,-1.60"/>
    </edge>
    <edge id="n0_0_n1_0" from="n0_0" to="n1_0" priority="2" type="perimeter">
        <lane id="n0_0_n1_0_0" index="0" speed="4.17" length="5.90" width="3.20" shape="1.60,7.80 1.60,13.70"/>
    </edge>
    <edge id="n0_1_n0_0" from="n0_1" to="n0_0" priority="2" type="perimeter">
        <lane id="n0_1_n0_0_0" index="0" speed="4.17" length="24.40" width="3.20" shape="32.20,1.60 7.80,1.60"/>
    </edge>
    <edge id="n0_1_n0_2" from="n0_1" to="n0_2" priority="2" type="perimeter">
        <lane id="n0_1_n0_2_0" index="0" speed="4.17" length="24.40" width="3.20" shape="47.80,-1.60 72.20,-1.60"/>
    </edge>
    <edge id="n0_1_n1_1" from="n0_1" to="n1_1" priority="1" type="cross">
        <lane id="n0_1_n1_1_0" index="0" speed="4.17" length="5.90" width="3.20" shape="41.60,7.80 41.60,13.70"/>
    </edge>
    <edge id="n0_2_n0_1" from="n0_2" to="n0_1" priority="2" type="perimeter">
        <lane id="n0_2_n0_1_0" index="0" speed="4.17" length="24.40" width="3.20" shape="72.20,1.60 47.80,1.60"/>
    </edge>
    <edge id="n0_2_n1_2" from="n0_2" to="n1_2" priority="2" type="perimeter">
        <lane id="n0_2_n1_2_0" index="0" speed="4.17" length="5.90" width="3.20" shape="81.60,7.80 81.60,13.70"/>
    </edge>
    <edge id="n1_0_entry" from="n1_0" to="entry" priority="2" type="entry">
        <lane id="n1_0_entry_0" index="0" speed="4.17" length="32.20" width="3.20" shape="-7.80,23.10 -40.00,23.10"/>
    </edge>
    <edge id="n1_0_n0_0" from="n1_0" to="n0_0" priority="2" type="perimeter">
        <lane id="n1_0_n0_0_0" index="0" speed="4.17" length="5.90" width="3.20" shape="-1.60,13.70 -1.60,7.80"/>
    </edge>
    <edge id="n1_0_n1_1" from="n1_0" to="n1_1" priority="1" type="aisle">
        <lane id="n1_0_n1_1_0" index="0" speed="4.17" length="24.40" width="3.20" shape="7.80,19.90 32.20,19.90"/>
    </edge>
    <edge id="n1_0_n2_0" from="n1_0" to="n2_0" priority="2" type="perimeter">
        <lane id="n1_0_n2_0_0" index="0" speed="4.17" length="5.90" width="3.20" shape="1.60,29.30 1.60,35.20"/>
    </edge>
    <edge id="n1_1_n0_1" from="n1_1" to="n0_1" priority="1" type="cross">
        <lane id="n1_1_n0_1_0" index="0" speed="4.17" length="5.90" width="3.20" shape="38.40,13.70 38.40,7.80"/>
    </edge>
    <edge id="n1_1_n1_0" from="n1_1" to="n1_0" priority="1" type="aisle">
        <lane id="n1_1_n1_0_0" index="0" speed="4.17" length="24.40" width="3.20" shape="32.20,23.10 7.80,23.10"/>
    </edge>
    <edge id="n1_1_n1_2" from="n1_1" to="n1_2" priority="1" type="aisle">
        <lane id="n1_1_n1_2_0" index="0" speed="4.17" length="24.40" width="3.20" shape="47.80,19.90 72.20,19.90"/>
    </edge>
    <edge id="n1_1_n2_1" from="n1_1" to="n2_1" priority="1" type="cross">
        <lane id="n1_1_n2_1_0" index="0" speed="4.17" length="5.90" width="3.20" shape="41.60,29.30 41.60,35.20"/>
    </edge>
    <edge id="n1_2_n0_2" from="n1_2" to="n0_2" priority="2" type="perimeter">
        <lane id="n1_2_n0_2_0" index="0" speed="4.17" length="5.90" width="3.20" shape="78.40,13.70 78.40,7.80"/>
    </edge>
    <edge id="n1_2_n1_1" from="n1_2" to="n1_1" priority="1" type="aisle">
        <lane id="n1_2_n1_1_0" index="0" speed="4.17" length="24.40" width="3.20" shape="72.20,23.10 47.80,23.10"/>
    </edge>
    <edge id="n1_2_n2_2" from="n1_2" to="n2_2" priority="2" type="perimeter">
        <lane id="n1_2_n2_2_0" index="0" speed="4.17" length="5.90" width="3.20" shape="81.60,29.30 81.60,35.20"/>
    </edge>
    <edge id="n2_0_n1_0" from="n2_0" to="n1_0" priority="2" type="perimeter">
        <lane id="n2_0_n1_0_0" index="0" speed="4.17" length="5.90" width="3.20" shape="-1.60,35.20 -1.60,29.30"/>
    </edge>
    <edge id="n2_0_n2_1" from="n2_0" to="n2_1" priority="2" type="perimeter">
        <lane id="n2_0_n2_1_0" index="0" speed="4.17" length="24.40" width="3.20" shape="7.80,41.40 32.20,41.40"/>
    </edge>
    <edge id="n2_1_n1_1" from="n2_1" to="n1_1" priority="1" type="cross">
        <lane id="n2_1_n1_1_0" index="0" speed="4.17" length="5.90" width="3.20" shape="38.40,35.20 38.40,29.30"/>
    </edge>
    <edge id="n2_1_n2_0" from="n2_1" to="n2_0" priority="2" type="perimeter">
        <lane id="n2_1_n2_0_0" index="0" speed="4.17" length="24.40" width="3.20" shape="32.20,44.60 7.80,44.60"/>
    </edge>
    <edge id="n2_1_n2_2" from="n2_1" to="n2_2" priority="2" type="perimeter">
        <lane id="n2_1_n2_2_0" index="0" speed="4.17" length="24.40" width="3.20" shape="47.80,41.40 72.20,41.40"/>
    </edge>
    <edge id="n2_2_n1_2" from="n2_2" to="n1_2" priority="2" type="perimeter">
        <lane id="n2_2_n1_2_0" index="0" speed="4.17" length="5.90" width="3.20" shape="78.40,35.20 78.40,29.30"/>
    </edge>
    <edge id="n2_2_n2_1" from="n2_2" to="n2_1" priority="2" type="perimeter">
        <lane id="n2_2_n2_1_0" index="0" speed="4.17" length="24.40" width="3.20" shape="72.20,44.60 47.80,44.60"/>
    </edge>

    <junction id="entry" type="priority" x="-40.00" y="21.50" incLanes="n1_0_entry_0" intLanes=":entry_0_0" shape="-40.00,21.50 -40.00,24.70 -40.00,21.50">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="n0_0" type="priority" x="0.00" y="0.00" incLanes="n1_0_n0_0_0 n0_1_n0_0_0" intLanes=":n0_0_0_0 :n0_0_1_0" shape="-3.20,-3.20 7.80,-3.20 7.80,7.80 -3.20,7.80" customShape="1">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="n0_1" type="priority" x="40.00" y="0.00" incLanes="n1_1_n0_1_0 n0_2_n0_1_0 n0_0_n0_1_0" intLanes=":n0_1_0_0 :n0_1_1_0 :n0_1_2_0 :n0_1_3_0 :n0_1_4_0 :n0_1_6_0" shape="32.20,-3.20 47.80,-3.20 47.80,7.80 32.20,7.80" customShape="1">
        <request index="0" response="001000" foes="001000" cont="0"/>
        <request index="1" response="111000" foes="111000" cont="0"/>
        <request index="2" response="000000" foes="100000" cont="0"/>
        <request index="3" response="000000" foes="100011" cont="0"/>
        <request index="4" response="000000" foes="000010" cont="0"/>
        <request index="5" response="001100" foes="001110" cont="1"/>
    </junction>
    <junction id="n0_2" type="priority" x="80.00" y="0.00" incLanes="n1_2_n0_2_0 n0_1_n0_2_0" intLanes=":n0_2_0_0 :n0_2_1_0" shape="72.20,-3.20 83.20,-3.20 83.20,7.80 72.20,7.80" customShape="1">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="n1_0" type="priority" x="0.00" y="21.50" incLanes="n2_0_n1_0_0 n1_1_n1_0_0 n0_0_n1_0_0 entry_n1_0_0" intLanes=":n1_0_0_0 :n1_0_1_0 :n1_0_12_0 :n1_0_3_0 :n1_0_4_0 :n1_0_5_0 :n1_0_6_0 :n1_0_7_0 :n1_0_13_0 :n1_0_9_0 :n1_0_10_0 :n1_0_11_0" shape="-7.80,13.70 7.80,13.70 7.80,29.30 -7.80,29.30" customShape="1">
        <request index="0"  response="000000000000" foes="000100010000" cont="0"/>
        <request index="1"  response="000000000000" foes="111100110000" cont="0"/>
        <request index="2"  response="000011000000" foes="110111110000" cont="1"/>
        <request index="3"  response="000010000000" foes="100010000000" cont="0"/>
        <request index="4"  response="000110000111" foes="100110000111" cont="0"/>
        <request index="5"  response="011110000110" foes="111110000110" cont="0"/>
        <request index="6"  response="000000000000" foes="010000000100" cont="0"/>
        <request index="7"  response="000000000000" foes="110000111100" cont="0"/>
        <request index="8"  response="000000000111" foes="110000110111" cont="1"/>
        <request index="9"  response="000000000010" foes="000000100010" cont="0"/>
        <request index="10" response="000111000110" foes="000111100110" cont="0"/>
        <request index="11" response="000110111110" foes="000110111110" cont="0"/>
    </junction>
    <junction id="n1_1" type="priority" x="40.00" y="21.50" incLanes="n2_1_n1_1_0 n1_2_n1_1_0 n0_1_n1_1_0 n1_0_n1_1_0" intLanes=":n1_1_0_0 :n1_1_1_0 :n1_1_12_0 :n1_1_3_0 :n1_1_4_0 :n1_1_5_0 :n1_1_6_0 :n1_1_7_0 :n1_1_13_0 :n1_1_9_0 :n1_1_10_0 :n1_1_11_0" shape="32.20,13.70 47.80,13.70 47.80,29.30 32.20,29.30" customShape="1">
        <request index="0"  response="000000000000" foes="000100010000" cont="0"/>
        <request index="1"  response="000000000000" foes="111100110000" cont="0"/>
        <request index="2"  response="000011000000" foes="110111110000" cont="1"/>
        <request index="3"  response="000010000000" foes="100010000000" cont="0"/>
        <request index="4"  response="000110000111" foes="100110000111" cont="0"/>
        <request index="5"  response="011110000110" foes="111110000110" cont="0"/>
        <request index="6"  response="000000000000" foes="010000000100" cont="0"/>
        <request index="7"  response="000000000000" foes="110000111100" cont="0"/>
        <request index="8"  response="000000000111" foes="110000110111" cont="1"/>
        <request index="9"  response="000000000010" foes="000000100010" cont="0"/>
        <request index="10" response="000111000110" foes="000111100110" cont="0"/>
        <request index="11" response="000110111110" foes="000110111110" cont="0"/>
    </junction>
    <junction id="n1_2" type="priority" x="80.00" y="21.50" incLanes="n2_2_n1_2_0 n0_2_n1_2_0 n1_1_n1_2_0" intLanes=":n1_2_0_0 :n1_2_1_0 :n1_2_2_0 :n1_2_6_0 :n1_2_4_0 :n1_2_5_0" shape="72.20,13.70 83.20,13.70 83.20,29.30 72.20,29.30" customShape="1">
        <request index="0" response="000000" foes="001000" cont="0"/>
        <request index="1" response="000000" foes="111000" cont="0"/>
        <request index="2" response="000000" foes="100000" cont="0"/>
        <request index="3" response="000011" foes="100011" cont="1"/>
        <request index="4" response="000010" foes="000010" cont="0"/>
        <request index="5" response="001110" foes="001110" cont="0"/>
    </junction>
    <junction id="n2_0" type="priority" x="0.00" y="43.00" incLanes="n2_1_n2_0_0 n1_0_n2_0_0" intLanes=":n2_0_0_0 :n2_0_1_0" shape="-3.20,35.20 7.80,35.20 7.80,46.20 -3.20,46.20" customShape="1">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="n2_1" type="priority" x="40.00" y="43.00" incLanes="n2_2_n2_1_0 n1_1_n2_1_0 n2_0_n2_1_0" intLanes=":n2_1_0_0 :n2_1_6_0 :n2_1_2_0 :n2_1_3_0 :n2_1_4_0 :n2_1_5_0" shape="32.20,35.20 47.80,35.20 47.80,46.20 32.20,46.20" customShape="1">
        <request index="0" response="000000" foes="001000" cont="0"/>
        <request index="1" response="110000" foes="111000" cont="1"/>
        <request index="2" response="100000" foes="100000" cont="0"/>
        <request index="3" response="100011" foes="100011" cont="0"/>
        <request index="4" response="000000" foes="000010" cont="0"/>
        <request index="5" response="000000" foes="001110" cont="0"/>
    </junction>
    <junction id="n2_2" type="priority" x="80.00" y="43.00" incLanes="n1_2_n2_2_0 n2_1_n2_2_0" intLanes=":n2_2_0_0 :n2_2_1_0" shape="72.20,35.20 83.20,35.20 83.20,46.20 72.20,46.20" customShape="1">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>

    <junction id=":n0_1_6_0" type="internal" x="36.40" y="-0.96" incLanes=":n0_1_5_0 n0_2_n0_1_0" intLanes=":n0_1_1_0 :n0_1_2_0 :n0_1_3_0"/>
    <junction id=":n1_0_12_0" type="internal" x="-0.96" y="25.10" incLanes=":n1_0_2_0 n0_0_n1_0_0" intLanes=":n1_0_4_0 :n1_0_5_0 :n1_0_6_0 :n1_0_7_0 :n1_0_10_0 :n1_0_11_0"/>
    <junction id=":n1_0_13_0" type="internal" x="0.96" y="17.90" incLanes=":n1_0_8_0 n2_0_n1_0_0" intLanes=":n1_0_0_0 :n1_0_1_0 :n1_0_4_0 :n1_0_5_0 :n1_0_10_0 :n1_0_11_0"/>
    <junction id=":n1_1_12_0" type="internal" x="39.04" y="25.10" incLanes=":n1_1_2_0 n0_1_n1_1_0" intLanes=":n1_1_4_0 :n1_1_5_0 :n1_1_6_0 :n1_1_7_0 :n1_1_10_0 :n1_1_11_0"/>
    <junction id=":n1_1_13_0" type="internal" x="40.96" y="17.90" incLanes=":n1_1_8_0 n2_1_n1_1_0" intLanes=":n1_1_0_0 :n1_1_1_0 :n1_1_4_0 :n1_1_5_0 :n1_1_10_0 :n1_1_11_0"/>
    <junction id=":n1_2_6_0" type="internal" x="80.96" y="17.90" incLanes=":n1_2_3_0 n2_2_n1_2_0" intLanes=":n1_2_0_0 :n1_2_1_0 :n1_2_5_0"/>
    <junction id=":n2_1_6_0" type="internal" x="43.60" y="43.96" incLanes=":n2_1_1_0 n2_0_n2_1_0" intLanes=":n2_1_3_0 :n2_1_4_0 :n2_1_5_0"/>

    <connection from="entry_n1_0" to="n1_0_n0_0" fromLane="0" toLane="0" via=":n1_0_9_0" dir="r" state="m"/>
    <connection from="entry_n1_0" to="n1_0_n1_1" fromLane="0" toLane="0" via=":n1_0_10_0" dir="s" state="m"/>
    <connection from="entry_n1_0" to="n1_0_n2_0" fromLane="0" toLane="0" via=":n1_0_11_0" dir="l" state="m"/>
    <connection from="n0_0_n0_1" to="n0_1_n0_2" fromLane="0" toLane="0" via=":n0_1_4_0" dir="s" state="M"/>
    <connection from="n0_0_n0_1" to="n0_1_n1_1" fromLane="0" toLane="0" via=":n0_1_5_0" dir="l" state="m"/>
    <connection from="n0_0_n1_0" to="n1_0_n1_1" fromLane="0" toLane="0" via=":n1_0_6_0" dir="r" state="M"/>
    <connection from="n0_0_n1_0" to="n1_0_n2_0" fromLane="0" toLane="0" via=":n1_0_7_0" dir="s" state="M"/>
    <connection from="n0_0_n1_0" to="n1_0_entry" fromLane="0" toLane="0" via=":n1_0_8_0" dir="l" state="m"/>
    <connection from="n0_1_n0_0" to="n0_0_n1_0" fromLane="0" toLane="0" via=":n0_0_1_0" dir="r" state="M"/>
    <connection from="n0_1_n0_2" to="n0_2_n1_2" fromLane="0" toLane="0" via=":n0_2_1_0" dir="l" state="M"/>
    <connection from="n0_1_n1_1" to="n1_1_n1_2" fromLane="0" toLane="0" via=":n1_1_6_0" dir="r" state="M"/>
    <connection from="n0_1_n1_1" to="n1_1_n2_1" fromLane="0" toLane="0" via=":n1_1_7_0" dir="s" state="M"/>
    <connection from="n0_1_n1_1" to="n1_1_n1_0" fromLane="0" toLane="0" via=":n1_1_8_0" dir="l" state="m"/>
    <connection from="n0_2_n0_1" to="n0_1_n1_1" fromLane="0" toLane="0" via=":n0_1_2_0" dir="r" state="M"/>
    <connection from="n0_2_n0_1" to="n0_1_n0_0" fromLane="0" toLane="0" via=":n0_1_3_0" dir="s" state="M"/>
    <connection from="n0_2_n1_2" to="n1_2_n2_2" fromLane="0" toLane="0" via=":n1_2_2_0" dir="s" state="M"/>
    <connection from="n0_2_n1_2" to="n1_2_n1_1" fromLane="0" toLane="0" via=":n1_2_3_0" dir="l" state="m"/>
    <connection from="n1_0_entry" to="entry_n1_0" fromLane="0" toLane="0" via=":entry_0_0" dir="t" state="M"/>
    <connection from="n1_0_n0_0" to="n0_0_n0_1" fromLane="0" toLane="0" via=":n0_0_0_0" dir="l" state="M"/>
    <connection from="n1_0_n1_1" to="n1_1_n0_1" fromLane="0" toLane="0" via=":n1_1_9_0" dir="r" state="m"/>
    <connection from="n1_0_n1_1" to="n1_1_n1_2" fromLane="0" toLane="0" via=":n1_1_10_0" dir="s" state="m"/>
    <connection from="n1_0_n1_1" to="n1_1_n2_1" fromLane="0" toLane="0" via=":n1_1_11_0" dir="l" state="m"/>
    <connection from="n1_0_n2_0" to="n2_0_n2_1" fromLane="0" toLane="0" via=":n2_0_1_0" dir="r" state="M"/>
    <connection from="n1_1_n0_1" to="n0_1_n0_0" fromLane="0" toLane="0" via=":n0_1_0_0" dir="r" state="m"/>
    <connection from="n1_1_n0_1" to="n0_1_n0_2" fromLane="0" toLane="0" via=":n0_1_1_0" dir="l" state="m"/>
    <connection from="n1_1_n1_0" to="n1_0_n2_0" fromLane="0" toLane="0" via=":n1_0_3_0" dir="r" state="m"/>
    <connection from="n1_1_n1_0" to="n1_0_entry" fromLane="0" toLane="0" via=":n1_0_4_0" dir="s" state="m"/>
    <connection from="n1_1_n1_0" to="n1_0_n0_0" fromLane="0" toLane="0" via=":n1_0_5_0" dir="l" state="m"/>
    <connection from="n1_1_n1_2" to="n1_2_n0_2" fromLane="0" toLane="0" via=":n1_2_4_0" dir="r" state="m"/>
    <connection from="n1_1_n1_2" to="n1_2_n2_2" fromLane="0" toLane="0" via=":n1_2_5_0" dir="l" state="m"/>
    <connection from="n1_1_n2_1" to="n2_1_n2_2" fromLane="0" toLane="0" via=":n2_1_2_0" dir="r" state="m"/>
    <connection from="n1_1_n2_1" to="n2_1_n2_0" fromLane="0" toLane="0" via=":n2_1_3_0" dir="l" state="m"/>
    <connection from="n1_2_n0_2" to="n0_2_n0_1" fromLane="0" toLane="0" via=":n0_2_0_0" dir="r" state="M"/>
    <connection from="n1_2_n1_1" to="n1_1_n2_1" fromLane="0" toLane="0" via=":n1_1_3_0" dir="r" state="m"/>
    <connection from="n1_2_n1_1" to="n1_1_n1_0" fromLane="0" toLane="0" via=":n1_1_4_0" dir="s" state="m"/>
    <connection from="n1_2_n1_1" to="n1_1_n0_1" fromLane="0" toLane="0" via=":n1_1_5_0" dir="l" state="m"/>
    <connection from="n1_2_n2_2" to="n2_2_n2_1" fromLane="0" toLane="0" via=":n2_2_0_0" dir="l" state="M"/>
    <connection from="n2_0_n1_0" to="n1_0_entry" fromLane="0" toLane="0" via=":n1_0_0_0" dir="r" state="M"/>
    <connection from="n2_0_n1_0" to="n1_0_n0_0" fromLane="0" toLane="0" via=":n1_0_1_0" dir="s" state="M"/>
    <connection from="n2_0_n1_0" to="n1_0_n1_1" fromLane="0" toLane="0" via=":n1_0_2_0" dir="l" state="m"/>
    <connection from="n2_0_n2_1" to="n2_1_n1_1" fromLane="0" toLane="0" via=":n2_1_4_0" dir="r" state="M"/>
    <connection from="n2_0_n2_1" to="n2_1_n2_2" fromLane="0" toLane="0" via=":n2_1_5_0" dir="s" state="M"/>
    <connection from="n2_1_n1_1" to="n1_1_n1_0" fromLane="0" toLane="0" via=":n1_1_0_0" dir="r" state="M"/>
    <connection from="n2_1_n1_1" to="n1_1_n0_1" fromLane="0" toLane="0" via=":n1_1_1_0" dir="s" state="M"/>
    <connection from="n2_1_n1_1" to="n1_1_n1_2" fromLane="0" toLane="0" via=":n1_1_2_0" dir="l" state="m"/>
    <connection from="n2_1_n2_0" to="n2_0_n1_0" fromLane="0" toLane="0" via=":n2_0_0_0" dir="l" state="M"/>
    <connection from="n2_1_n2_2" to="n2_2_n1_2" fromLane="0" toLane="0" via=":n2_2_1_0" dir="r" state="M"/>
    <connection from="n2_2_n1_2" to="n1_2_n1_1" fromLane="0" toLane="0" via=":n1_2_0_0" dir="r" state="M"/>
    <connection from="n2_2_n1_2" to="n1_2_n0_2" fromLane="0" toLane="0" via=":n1_2_1_0" dir="s" state="M"/>
    <connection from="n2_2_n2_1" to="n2_1_n2_0" fromLane="0" toLane="0" via=":n2_1_0_0" dir="s" state="M"/>
    <connection from="n2_2_n2_1" to="n2_1_n1_1" fromLane="0" toLane="0" via=":n2_1_1_0" dir="l" state="m"/>

    <connection from=":entry_0" to="entry_n1_0" fromLane="0" toLane="0" dir="t" state="M"/>
    <connection from=":n0_0_0" to="n0_0_n0_1" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":n0_0_1" to="n0_0_n1_0" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":n0_1_0" to="n0_1_n0_0" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":n0_1_1" to="n0_1_n0_2" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":n0_1_2" to="n0_1_n1_1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":n0_1_3" to="n0_1_n0_0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n0_1_4" to="n0_1_n0_2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n0_1_5" to="n0_1_n1_1" fromLane="0" toLane="0" via=":n0_1_6_0" dir="l" state="m"/>
    <connection from=":n0_1_6" to="n0_1_n1_1" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":n0_2_0" to="n0_2_n0_1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":n0_2_1" to="n0_2_n1_2" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":n1_0_0" to="n1_0_entry" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":n1_0_1" to="n1_0_n0_0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n1_0_2" to="n1_0_n1_1" fromLane="0" toLane="0" via=":n1_0_12_0" dir="l" state="m"/>
    <connection from=":n1_0_12" to="n1_0_n1_1" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":n1_0_3" to="n1_0_n2_0" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":n1_0_4" to="n1_0_entry" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n1_0_5" to="n1_0_n0_0" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":n1_0_6" to="n1_0_n1_1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":n1_0_7" to="n1_0_n2_0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n1_0_8" to="n1_0_entry" fromLane="0" toLane="0" via=":n1_0_13_0" dir="l" state="m"/>
    <connection from=":n1_0_13" to="n1_0_entry" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":n1_0_9" to="n1_0_n0_0" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":n1_0_10" to="n1_0_n1_1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n1_0_11" to="n1_0_n2_0" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":n1_1_0" to="n1_1_n1_0" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":n1_1_1" to="n1_1_n0_1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n1_1_2" to="n1_1_n1_2" fromLane="0" toLane="0" via=":n1_1_12_0" dir="l" state="m"/>
    <connection from=":n1_1_12" to="n1_1_n1_2" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":n1_1_3" to="n1_1_n2_1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":n1_1_4" to="n1_1_n1_0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n1_1_5" to="n1_1_n0_1" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":n1_1_6" to="n1_1_n1_2" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":n1_1_7" to="n1_1_n2_1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n1_1_8" to="n1_1_n1_0" fromLane="0" toLane="0" via=":n1_1_13_0" dir="l" state="m"/>
    <connection from=":n1_1_13" to="n1_1_n1_0" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":n1_1_9" to="n1_1_n0_1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":n1_1_10" to="n1_1_n1_2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n1_1_11" to="n1_1_n2_1" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":n1_2_0" to="n1_2_n1_1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":n1_2_1" to="n1_2_n0_2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n1_2_2" to="n1_2_n2_2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n1_2_3" to="n1_2_n1_1" fromLane="0" toLane="0" via=":n1_2_6_0" dir="l" state="m"/>
    <connection from=":n1_2_6" to="n1_2_n1_1" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":n1_2_4" to="n1_2_n0_2" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":n1_2_5" to="n1_2_n2_2" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":n2_0_0" to="n2_0_n1_0" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":n2_0_1" to="n2_0_n2_1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":n2_1_0" to="n2_1_n2_0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n2_1_1" to="n2_1_n1_1" fromLane="0" toLane="0" via=":n2_1_6_0" dir="l" state="m"/>
    <connection from=":n2_1_6" to="n2_1_n1_1" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":n2_1_2" to="n2_1_n2_2" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":n2_1_3" to="n2_1_n2_0" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":n2_1_4" to="n2_1_n1_1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":n2_1_5" to="n2_1_n2_2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":n2_2_0" to="n2_2_n2_1" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":n2_2_1" to="n2_2_n1_2" fromLane="0" toLane="0" dir="r" state="M"/>

</net>
