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
    <vehicle id="p_pa_n0_3_n0_2_0" type="car" depart="0" departPos="stop">
        <route edges="n0_3_n0_2" />
        <stop parkingArea="pa_n0_3_n0_2" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="p_pa_n0_3_n0_2_1" type="car" depart="0" departPos="stop">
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
    <vehicle id="p_pa_n2_1_n2_2_0" type="car" depart="0" departPos="stop">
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
    <vehicle id="p_pa_n2_3_n2_2_4" type="car" depart="0" departPos="stop">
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
    <vehicle id="p_pa_n3_2_n3_3_3" type="car" depart="0" departPos="stop">
        <route edges="n3_2_n3_3" />
        <stop parkingArea="pa_n3_2_n3_3" duration="1000000" parking="true" />
    </vehicle>
    <vehicle id="m0" type="avp" depart="2" departSpeed="0"><param key="avp.pickup_at" value="120"/>
        <route edges="entry_n1_0" />
    </vehicle>
    <vehicle id="m1" type="avp" depart="6" departSpeed="0">
        <route edges="entry_n1_0" />
    </vehicle>
    <vehicle id="m2" type="avp" depart="10" departSpeed="0">
        <route edges="entry_n1_0" />
    </vehicle>
    <vehicle id="m3" type="avp" depart="14" departSpeed="0">
        <route edges="entry_n1_0" />
    </vehicle>
    <vehicle id="m4" type="avp" depart="18" departSpeed="0">
        <route edges="entry_n1_0" />
    </vehicle>
    <vehicle id="bg0" type="car" depart="26">
        <route edges="entry_n1_0 n1_0_n1_1 n1_1_n1_2 n1_2_n2_2 n2_2_n3_2 n3_2_n3_3 n3_3_n2_3 n2_3_n2_2 n2_2_n1_2 n1_2_n1_1 n1_1_n1_0 n1_0_entry" />
        <stop parkingArea="pa_n3_2_n3_3" duration="154.383" parking="true" />
    </vehicle>
    <vehicle id="bg1" type="car" depart="43.776">
        <route edges="entry_n1_0 n1_0_n1_1 n1_1_n1_2 n1_2_n0_2 n0_2_n0_1 n0_1_n0_0 n0_0_n1_0 n1_0_entry" />
        <stop parkingArea="pa_n1_1_n1_2" duration="124.361" parking="true" />
    </vehicle>
    <vehicle id="bg2" type="car" depart="76.363">
        <route edges="entry_n1_0 n1_0_n1_1 n1_1_n2_1 n2_1_n2_0 n2_0_n1_0 n1_0_entry" />
        <stop parkingArea="pa_n2_1_n2_0" duration="156.897" parking="true" />
    </vehicle>
    <vehicle id="bg3" type="car" depart="116.781">
        <route edges="entry_n1_0 n1_0_n1_1 n1_1_n1_2 n1_2_n1_3 n1_3_n0_3 n0_3_n0_2 n0_2_n0_1 n0_1_n0_0 n0_0_n1_0 n1_0_entry" />
        <stop parkingArea="pa_n0_3_n0_2" duration="107.835" parking="true" />
    </vehicle>
    <vehicle id="bg4" type="car" depart="141.959">
        <route edges="entry_n1_0 n1_0_n1_1 n1_1_n0_1 n0_1_n0_0 n0_0_n1_0 n1_0_entry" />
        <stop parkingArea="pa_n0_1_n0_0" duration="205.871" parking="true" />
    </vehicle>
    <vehicle id="bg5" type="car" depart="228.187">
        <route edges="entry_n1_0 n1_0_n1_1 n1_1_n1_2 n1_2_n0_2 n0_2_n0_1 n0_1_n0_0 n0_0_n1_0 n1_0_entry" />
        <stop parkingArea="pa_n0_2_n0_1" duration="98.528" parking="true" />
    </vehicle>
    <vehicle id="bg6" type="car" depart="231.847">
        <route edges="entry_n1_0 n1_0_n2_0 n2_0_n2_1 n2_1_n1_1 n1_1_n1_0 n1_0_entry" />
        <stop parkingArea="pa_n2_0_n2_1" duration="104.199" parking="true" />
    </vehicle>
    <vehicle id="bg7" type="car" depart="242.124">
        <route edges="entry_n1_0 n1_0_n1_1 n1_1_n1_2 n1_2_n0_2 n0_2_n0_1 n0_1_n0_0 n0_0_n1_0 n1_0_entry" />
        <stop parkingArea="pa_n1_1_n1_2" duration="132.057" parking="true" />
    </vehicle>
    <vehicle id="bg8" type="car" depart="246.306">
        <route edges="entry_n1_0 n1_0_n1_1 n1_1_n2_1 n2_1_n2_2 n2_2_n1_2 n1_2_n1_1 n1_1_n1_0 n1_0_entry" />
        <stop parkingArea="pa_n2_1_n2_2" duration="125.3" parking="true" />
    </vehicle>
    <vehicle id="bg9" type="car" depart="287.299">
        <route edges="entry_n1_0 n1_0_n0_0 n0_0_n0_1 n0_1_n1_1 n1_1_n1_0 n1_0_entry" />
        <stop parkingArea="pa_n1_1_n1_0" duration="166.558" parking="true" />
    </vehicle>
</routes>
