<?xml version="1.0" encoding="UTF-8"?>
<routes>
    <vType id="car" length="4.5" width="1.8" minGap="1" maxSpeed="4.167" accel="1.0" decel="2.5" sigma="0" speedDev="0" />
    <vType id="avp" color="0,0,255" length="4.5" width="1.8" minGap="1" maxSpeed="4.167" accel="1.0" decel="2.5" sigma="0" speedDev="0">
        <param key="avp" value="true" />
    </vType>
    <vehicle id="p_pa_n0_1_n0_0_0" type="car" depart="0" departPos="stop">
        <route edges="n0_1_n0_0" />
        <stop parkingArea="pa_n0_1_n0_0" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n0_1_n0_0_1" type="car" depart="0" departPos="stop">
        <route edges="n0_1_n0_0" />
        <stop parkingArea="pa_n0_1_n0_0" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n0_2_n0_1_0" type="car" depart="0" departPos="stop">
        <route edges="n0_2_n0_1" />
        <stop parkingArea="pa_n0_2_n0_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n0_2_n0_1_1" type="car" depart="0" departPos="stop">
        <route edges="n0_2_n0_1" />
        <stop parkingArea="pa_n0_2_n0_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n0_2_n0_1_2" type="car" depart="0" departPos="stop">
        <route edges="n0_2_n0_1" />
        <stop parkingArea="pa_n0_2_n0_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_0_n1_1_0" type="car" depart="0" departPos="stop">
        <route edges="n1_0_n1_1" />
        <stop parkingArea="pa_n1_0_n1_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_0_n1_1_1" type="car" depart="0" departPos="stop">
        <route edges="n1_0_n1_1" />
        <stop parkingArea="pa_n1_0_n1_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_1_n1_0_0" type="car" depart="0" departPos="stop">
        <route edges="n1_1_n1_0" />
        <stop parkingArea="pa_n1_1_n1_0" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_1_n1_2_0" type="car" depart="0" departPos="stop">
        <route edges="n1_1_n1_2" />
        <stop parkingArea="pa_n1_1_n1_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_1_n1_2_1" type="car" depart="0" departPos="stop">
        <route edges="n1_1_n1_2" />
        <stop parkingArea="pa_n1_1_n1_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_1_n1_2_2" type="car" depart="0" departPos="stop">
        <route edges="n1_1_n1_2" />
        <stop parkingArea="pa_n1_1_n1_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_1_n1_2_3" type="car" depart="0" departPos="stop">
        <route edges="n1_1_n1_2" />
        <stop parkingArea="pa_n1_1_n1_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_2_n1_1_0" type="car" depart="0" departPos="stop">
        <route edges="n1_2_n1_1" />
        <stop parkingArea="pa_n1_2_n1_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_2_n1_1_1" type="car" depart="0" departPos="stop">
        <route edges="n1_2_n1_1" />
        <stop parkingArea="pa_n1_2_n1_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_1_n2_2_0" type="car" depart="0" departPos="stop">
        <route edges="n2_1_n2_2" />
        <stop parkingArea="pa_n2_1_n2_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_1_n2_2_1" type="car" depart="0" departPos="stop">
        <route edges="n2_1_n2_2" />
        <stop parkingArea="pa_n2_1_n2_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_1_n2_2_2" type="car" depart="0" departPos="stop">
        <route edges="n2_1_n2_2" />
        <stop parkingArea="pa_n2_1_n2_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_1_n2_2_3" type="car" depart="0" departPos="stop">
        <route edges="n2_1_n2_2" />
        <stop parkingArea="pa_n2_1_n2_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_1_n2_2_4" type="car" depart="0" departPos="stop">
        <route edges="n2_1_n2_2" />
        <stop parkingArea="pa_n2_1_n2_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="n0" type="avp" depart="1" departSpeed="0">
        <route edges="entry_n1_0" />
    </vehicle>
    <vehicle id="n1" type="avp" depart="6" departSpeed="0">
        <route edges="entry_n1_0" />
    </vehicle>
</routes>
