<?xml version="1.0" encoding="UTF-8"?>
<routes>
    <vType id="car" length="4.5" width="1.8" minGap="1" maxSpeed="4.167" accel="1.0" decel="2.5" sigma="0" speedDev="0" />
    <vType id="avp" color="0,0,255" length="4.5" width="1.8" minGap="1" maxSpeed="4.167" accel="1.0" decel="2.5" sigma="0" speedDev="0">
        <param key="avp" value="true" />
        <param key="avp.parking" value="proximity" />
    </vType>
    <vehicle id="p_pa_n0_1_n0_0_0" type="car" depart="0" departPos="stop">
        <route edges="n0_1_n0_0" />
        <stop parkingArea="pa_n0_1_n0_0" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n0_1_n0_0_1" type="car" depart="0" departPos="stop">
        <route edges="n0_1_n0_0" />
        <stop parkingArea="pa_n0_1_n0_0" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n0_1_n0_0_2" type="car" depart="0" departPos="stop">
        <route edges="n0_1_n0_0" />
        <stop parkingArea="pa_n0_1_n0_0" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n0_1_n0_0_3" type="car" depart="0" departPos="stop">
        <route edges="n0_1_n0_0" />
        <stop parkingArea="pa_n0_1_n0_0" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n0_1_n0_0_4" type="car" depart="0" departPos="stop">
        <route edges="n0_1_n0_0" />
        <stop parkingArea="pa_n0_1_n0_0" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n0_1_n0_0_5" type="car" depart="0" departPos="stop">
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
    <vehicle id="p_pa_n0_2_n0_1_3" type="car" depart="0" departPos="stop">
        <route edges="n0_2_n0_1" />
        <stop parkingArea="pa_n0_2_n0_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n0_2_n0_1_4" type="car" depart="0" departPos="stop">
        <route edges="n0_2_n0_1" />
        <stop parkingArea="pa_n0_2_n0_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n0_2_n0_1_5" type="car" depart="0" departPos="stop">
        <route edges="n0_2_n0_1" />
        <stop parkingArea="pa_n0_2_n0_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n0_3_n0_2_0" type="car" depart="0" departPos="stop">
        <route edges="n0_3_n0_2" />
        <stop parkingArea="pa_n0_3_n0_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n0_3_n0_2_1" type="car" depart="0" departPos="stop">
        <route edges="n0_3_n0_2" />
        <stop parkingArea="pa_n0_3_n0_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n0_3_n0_2_2" type="car" depart="0" departPos="stop">
        <route edges="n0_3_n0_2" />
        <stop parkingArea="pa_n0_3_n0_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n0_3_n0_2_3" type="car" depart="0" departPos="stop">
        <route edges="n0_3_n0_2" />
        <stop parkingArea="pa_n0_3_n0_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n0_3_n0_2_4" type="car" depart="0" departPos="stop">
        <route edges="n0_3_n0_2" />
        <stop parkingArea="pa_n0_3_n0_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n0_3_n0_2_5" type="car" depart="0" departPos="stop">
        <route edges="n0_3_n0_2" />
        <stop parkingArea="pa_n0_3_n0_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_0_n1_1_0" type="car" depart="0" departPos="stop">
        <route edges="n1_0_n1_1" />
        <stop parkingArea="pa_n1_0_n1_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_0_n1_1_1" type="car" depart="0" departPos="stop">
        <route edges="n1_0_n1_1" />
        <stop parkingArea="pa_n1_0_n1_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_0_n1_1_2" type="car" depart="0" departPos="stop">
        <route edges="n1_0_n1_1" />
        <stop parkingArea="pa_n1_0_n1_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_0_n1_1_3" type="car" depart="0" departPos="stop">
        <route edges="n1_0_n1_1" />
        <stop parkingArea="pa_n1_0_n1_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_0_n1_1_4" type="car" depart="0" departPos="stop">
        <route edges="n1_0_n1_1" />
        <stop parkingArea="pa_n1_0_n1_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_0_n1_1_5" type="car" depart="0" departPos="stop">
        <route edges="n1_0_n1_1" />
        <stop parkingArea="pa_n1_0_n1_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_1_n1_0_0" type="car" depart="0" departPos="stop">
        <route edges="n1_1_n1_0" />
        <stop parkingArea="pa_n1_1_n1_0" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_1_n1_0_1" type="car" depart="0" departPos="stop">
        <route edges="n1_1_n1_0" />
        <stop parkingArea="pa_n1_1_n1_0" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_1_n1_0_2" type="car" depart="0" departPos="stop">
        <route edges="n1_1_n1_0" />
        <stop parkingArea="pa_n1_1_n1_0" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_1_n1_0_3" type="car" depart="0" departPos="stop">
        <route edges="n1_1_n1_0" />
        <stop parkingArea="pa_n1_1_n1_0" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_1_n1_0_4" type="car" depart="0" departPos="stop">
        <route edges="n1_1_n1_0" />
        <stop parkingArea="pa_n1_1_n1_0" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_1_n1_0_5" type="car" depart="0" departPos="stop">
        <route edges="n1_1_n1_0" />
        <stop parkingArea="pa_n1_1_n1_0" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_1_n1_0_6" type="car" depart="0" departPos="stop">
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
    <vehicle id="p_pa_n1_1_n1_2_4" type="car" depart="0" departPos="stop">
        <route edges="n1_1_n1_2" />
        <stop parkingArea="pa_n1_1_n1_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_1_n1_2_5" type="car" depart="0" departPos="stop">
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
    <vehicle id="p_pa_n1_2_n1_1_2" type="car" depart="0" departPos="stop">
        <route edges="n1_2_n1_1" />
        <stop parkingArea="pa_n1_2_n1_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_2_n1_1_3" type="car" depart="0" departPos="stop">
        <route edges="n1_2_n1_1" />
        <stop parkingArea="pa_n1_2_n1_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_2_n1_1_4" type="car" depart="0" departPos="stop">
        <route edges="n1_2_n1_1" />
        <stop parkingArea="pa_n1_2_n1_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_2_n1_1_5" type="car" depart="0" departPos="stop">
        <route edges="n1_2_n1_1" />
        <stop parkingArea="pa_n1_2_n1_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_2_n1_1_6" type="car" depart="0" departPos="stop">
        <route edges="n1_2_n1_1" />
        <stop parkingArea="pa_n1_2_n1_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_2_n1_3_0" type="car" depart="0" departPos="stop">
        <route edges="n1_2_n1_3" />
        <stop parkingArea="pa_n1_2_n1_3" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_2_n1_3_1" type="car" depart="0" departPos="stop">
        <route edges="n1_2_n1_3" />
        <stop parkingArea="pa_n1_2_n1_3" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_2_n1_3_2" type="car" depart="0" departPos="stop">
        <route edges="n1_2_n1_3" />
        <stop parkingArea="pa_n1_2_n1_3" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_2_n1_3_3" type="car" depart="0" departPos="stop">
        <route edges="n1_2_n1_3" />
        <stop parkingArea="pa_n1_2_n1_3" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_2_n1_3_4" type="car" depart="0" departPos="stop">
        <route edges="n1_2_n1_3" />
        <stop parkingArea="pa_n1_2_n1_3" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_3_n1_2_0" type="car" depart="0" departPos="stop">
        <route edges="n1_3_n1_2" />
        <stop parkingArea="pa_n1_3_n1_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_3_n1_2_1" type="car" depart="0" departPos="stop">
        <route edges="n1_3_n1_2" />
        <stop parkingArea="pa_n1_3_n1_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_3_n1_2_2" type="car" depart="0" departPos="stop">
        <route edges="n1_3_n1_2" />
        <stop parkingArea="pa_n1_3_n1_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_3_n1_2_3" type="car" depart="0" departPos="stop">
        <route edges="n1_3_n1_2" />
        <stop parkingArea="pa_n1_3_n1_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_3_n1_2_4" type="car" depart="0" departPos="stop">
        <route edges="n1_3_n1_2" />
        <stop parkingArea="pa_n1_3_n1_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n1_3_n1_2_5" type="car" depart="0" departPos="stop">
        <route edges="n1_3_n1_2" />
        <stop parkingArea="pa_n1_3_n1_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_0_n2_1_0" type="car" depart="0" departPos="stop">
        <route edges="n2_0_n2_1" />
        <stop parkingArea="pa_n2_0_n2_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_0_n2_1_1" type="car" depart="0" departPos="stop">
        <route edges="n2_0_n2_1" />
        <stop parkingArea="pa_n2_0_n2_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_0_n2_1_2" type="car" depart="0" departPos="stop">
        <route edges="n2_0_n2_1" />
        <stop parkingArea="pa_n2_0_n2_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_0_n2_1_3" type="car" depart="0" departPos="stop">
        <route edges="n2_0_n2_1" />
        <stop parkingArea="pa_n2_0_n2_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_0_n2_1_4" type="car" depart="0" departPos="stop">
        <route edges="n2_0_n2_1" />
        <stop parkingArea="pa_n2_0_n2_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_0_n2_1_5" type="car" depart="0" departPos="stop">
        <route edges="n2_0_n2_1" />
        <stop parkingArea="pa_n2_0_n2_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_1_n2_0_0" type="car" depart="0" departPos="stop">
        <route edges="n2_1_n2_0" />
        <stop parkingArea="pa_n2_1_n2_0" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_1_n2_0_1" type="car" depart="0" departPos="stop">
        <route edges="n2_1_n2_0" />
        <stop parkingArea="pa_n2_1_n2_0" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_1_n2_0_2" type="car" depart="0" departPos="stop">
        <route edges="n2_1_n2_0" />
        <stop parkingArea="pa_n2_1_n2_0" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_1_n2_0_3" type="car" depart="0" departPos="stop">
        <route edges="n2_1_n2_0" />
        <stop parkingArea="pa_n2_1_n2_0" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_1_n2_0_4" type="car" depart="0" departPos="stop">
        <route edges="n2_1_n2_0" />
        <stop parkingArea="pa_n2_1_n2_0" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_1_n2_0_5" type="car" depart="0" departPos="stop">
        <route edges="n2_1_n2_0" />
        <stop parkingArea="pa_n2_1_n2_0" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_1_n2_0_6" type="car" depart="0" departPos="stop">
        <route edges="n2_1_n2_0" />
        <stop parkingArea="pa_n2_1_n2_0" duration="1000000" parking="true" />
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
    <vehicle id="p_pa_n2_1_n2_2_5" type="car" depart="0" departPos="stop">
        <route edges="n2_1_n2_2" />
        <stop parkingArea="pa_n2_1_n2_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_2_n2_1_0" type="car" depart="0" departPos="stop">
        <route edges="n2_2_n2_1" />
        <stop parkingArea="pa_n2_2_n2_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_2_n2_1_1" type="car" depart="0" departPos="stop">
        <route edges="n2_2_n2_1" />
        <stop parkingArea="pa_n2_2_n2_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_2_n2_1_2" type="car" depart="0" departPos="stop">
        <route edges="n2_2_n2_1" />
        <stop parkingArea="pa_n2_2_n2_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_2_n2_1_3" type="car" depart="0" departPos="stop">
        <route edges="n2_2_n2_1" />
        <stop parkingArea="pa_n2_2_n2_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_2_n2_1_4" type="car" depart="0" departPos="stop">
        <route edges="n2_2_n2_1" />
        <stop parkingArea="pa_n2_2_n2_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_2_n2_1_5" type="car" depart="0" departPos="stop">
        <route edges="n2_2_n2_1" />
        <stop parkingArea="pa_n2_2_n2_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_2_n2_3_0" type="car" depart="0" departPos="stop">
        <route edges="n2_2_n2_3" />
        <stop parkingArea="pa_n2_2_n2_3" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_2_n2_3_1" type="car" depart="0" departPos="stop">
        <route edges="n2_2_n2_3" />
        <stop parkingArea="pa_n2_2_n2_3" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_2_n2_3_2" type="car" depart="0" departPos="stop">
        <route edges="n2_2_n2_3" />
        <stop parkingArea="pa_n2_2_n2_3" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_2_n2_3_3" type="car" depart="0" departPos="stop">
        <route edges="n2_2_n2_3" />
        <stop parkingArea="pa_n2_2_n2_3" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_2_n2_3_4" type="car" depart="0" departPos="stop">
        <route edges="n2_2_n2_3" />
        <stop parkingArea="pa_n2_2_n2_3" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_2_n2_3_5" type="car" depart="0" departPos="stop">
        <route edges="n2_2_n2_3" />
        <stop parkingArea="pa_n2_2_n2_3" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_2_n2_3_6" type="car" depart="0" departPos="stop">
        <route edges="n2_2_n2_3" />
        <stop parkingArea="pa_n2_2_n2_3" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_2_n2_3_7" type="car" depart="0" departPos="stop">
        <route edges="n2_2_n2_3" />
        <stop parkingArea="pa_n2_2_n2_3" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_3_n2_2_0" type="car" depart="0" departPos="stop">
        <route edges="n2_3_n2_2" />
        <stop parkingArea="pa_n2_3_n2_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_3_n2_2_1" type="car" depart="0" departPos="stop">
        <route edges="n2_3_n2_2" />
        <stop parkingArea="pa_n2_3_n2_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_3_n2_2_2" type="car" depart="0" departPos="stop">
        <route edges="n2_3_n2_2" />
        <stop parkingArea="pa_n2_3_n2_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n2_3_n2_2_3" type="car" depart="0" departPos="stop">
        <route edges="n2_3_n2_2" />
        <stop parkingArea="pa_n2_3_n2_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n3_0_n3_1_0" type="car" depart="0" departPos="stop">
        <route edges="n3_0_n3_1" />
        <stop parkingArea="pa_n3_0_n3_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n3_0_n3_1_1" type="car" depart="0" departPos="stop">
        <route edges="n3_0_n3_1" />
        <stop parkingArea="pa_n3_0_n3_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n3_0_n3_1_2" type="car" depart="0" departPos="stop">
        <route edges="n3_0_n3_1" />
        <stop parkingArea="pa_n3_0_n3_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n3_0_n3_1_3" type="car" depart="0" departPos="stop">
        <route edges="n3_0_n3_1" />
        <stop parkingArea="pa_n3_0_n3_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n3_0_n3_1_4" type="car" depart="0" departPos="stop">
        <route edges="n3_0_n3_1" />
        <stop parkingArea="pa_n3_0_n3_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n3_0_n3_1_5" type="car" depart="0" departPos="stop">
        <route edges="n3_0_n3_1" />
        <stop parkingArea="pa_n3_0_n3_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n3_0_n3_1_6" type="car" depart="0" departPos="stop">
        <route edges="n3_0_n3_1" />
        <stop parkingArea="pa_n3_0_n3_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n3_0_n3_1_7" type="car" depart="0" departPos="stop">
        <route edges="n3_0_n3_1" />
        <stop parkingArea="pa_n3_0_n3_1" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n3_1_n3_2_0" type="car" depart="0" departPos="stop">
        <route edges="n3_1_n3_2" />
        <stop parkingArea="pa_n3_1_n3_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n3_1_n3_2_1" type="car" depart="0" departPos="stop">
        <route edges="n3_1_n3_2" />
        <stop parkingArea="pa_n3_1_n3_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n3_1_n3_2_2" type="car" depart="0" departPos="stop">
        <route edges="n3_1_n3_2" />
        <stop parkingArea="pa_n3_1_n3_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n3_1_n3_2_3" type="car" depart="0" departPos="stop">
        <route edges="n3_1_n3_2" />
        <stop parkingArea="pa_n3_1_n3_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n3_1_n3_2_4" type="car" depart="0" departPos="stop">
        <route edges="n3_1_n3_2" />
        <stop parkingArea="pa_n3_1_n3_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n3_2_n3_3_0" type="car" depart="0" departPos="stop">
        <route edges="n3_2_n3_3" />
        <stop parkingArea="pa_n3_2_n3_3" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n3_2_n3_3_1" type="car" depart="0" departPos="stop">
        <route edges="n3_2_n3_3" />
        <stop parkingArea="pa_n3_2_n3_3" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n3_2_n3_3_2" type="car" depart="0" departPos="stop">
        <route edges="n3_2_n3_3" />
        <stop parkingArea="pa_n3_2_n3_3" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="jam1_w" type="car" depart="0" departPos="12.25">
        <route edges="n0_1_n0_0" />
        <stop lane="n0_1_n0_0_0" endPos="12.45" duration="1000000" />
    </vehicle>
    <vehicle id="jam1_e" type="car" depart="0" departPos="16.25">
        <route edges="n0_0_n0_1" />
        <stop lane="n0_0_n0_1_0" endPos="16.45" duration="1000000" />
    </vehicle>
    <vehicle id="jam2_a" type="car" depart="0" departPos="7.5">
        <route edges="n2_1_n2_2" />
        <stop lane="n2_1_n2_2_0" endPos="7.7" duration="1000000" />
    </vehicle>
    <vehicle id="jam2_b" type="car" depart="0" departPos="13">
        <route edges="n2_1_n2_2" />
        <stop lane="n2_1_n2_2_0" endPos="13.2" duration="1000000" />
    </vehicle>
    <vehicle id="jam2_c" type="car" depart="0" departPos="19">
        <route edges="n2_2_n2_1" />
        <stop lane="n2_2_n2_1_0" endPos="19.2" duration="1000000" />
    </vehicle>
    <vehicle id="ego1" type="avp" depart="5" departSpeed="0">
        <route edges="entry_n1_0" />
        <param key="avp.bays" value="pa_n0_1_n0_0:6 pa_n2_1_n2_2:6 pa_n3_1_n3_2:5" />
    </vehicle>
    <vehicle id="ego2" type="avp" depart="20" departSpeed="0">
        <route edges="entry_n1_0" />
        <param key="avp.bays" value="pa_n2_1_n2_0:7" />
    </vehicle>
    <vehicle id="ego3" type="avp" depart="40" departSpeed="0">
        <route edges="entry_n1_0" />
        <param key="avp.bays" value="pa_n3_2_n3_3:3" />
    </vehicle>
    <vehicle id="ego4" type="avp" depart="55" departSpeed="0">
        <route edges="entry_n1_0" />
        <param key="avp.bays" value="pa_n0_2_n0_1:7" />
    </vehicle>
</routes>
