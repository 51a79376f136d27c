<?xml version="1.0" encoding="UTF-8"?>
<routes>
    <vType id="bg" length="4.5" width="1.8" minGap="1" maxSpeed="4.167" accel="1.0" decel="2.5" sigma="0.5" speedFactor="normc(1,0.1,0.8,1.2)" />
    <flow id="bg_n1_1_n1_2" type="bg" begin="24.1" period="exp(0.025)" number="2">
        <route edges="entry_n1_0 n1_0_n1_1 n1_1_n1_2 n1_2_n2_2 n2_2_n3_2 n3_2_n3_1 n3_1_n2_1 n2_1_n1_1 n1_1_n1_0 n1_0_entry" />
        <stop parkingArea="pa_n1_1_n1_2" duration="100.8" parking="true" />
    </flow>
    <flow id="bg_n0_3_n0_2" type="bg" begin="31.6" period="exp(0.025)" number="2">
        <route edges="entry_n1_0 n1_0_n1_1 n1_1_n1_2 n1_2_n1_3 n1_3_n0_3 n0_3_n0_2 n0_2_n1_2 n1_2_n1_1 n1_1_n1_0 n1_0_entry" />
        <stop parkingArea="pa_n0_3_n0_2" duration="85.2" parking="true" />
    </flow>
    <flow id="bg_n2_0_n2_1" type="bg" begin="45.4" period="exp(0.025)" number="2">
        <route edges="entry_n1_0 n1_0_n2_0 n2_0_n2_1 n2_1_n1_1 n1_1_n1_0 n1_0_entry" />
        <stop parkingArea="pa_n2_0_n2_1" duration="105.8" parking="true" />
    </flow>
    <flow id="bg_n1_2_n1_3" type="bg" begin="49.3" period="exp(0.025)" number="2">
        <route edges="entry_n1_0 n1_0_n1_1 n1_1_n1_2 n1_2_n1_3 n1_3_n0_3 n0_3_n0_2 n0_2_n1_2 n1_2_n1_1 n1_1_n1_0 n1_0_entry" />
        <stop parkingArea="pa_n1_2_n1_3" duration="143.9" parking="true" />
    </flow>
</routes>
