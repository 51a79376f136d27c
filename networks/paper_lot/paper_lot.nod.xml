<?xml version="1.0" encoding="UTF-8"?>
<nodes>
    <node id="n0_0" x="0" y="0" type="priority" shape="-3.2,-3.2 7.8,-3.2 7.8,7.8 -3.2,7.8" />
    <node id="n0_1" x="40" y="0" type="priority" shape="32.2,-3.2 47.8,-3.2 47.8,7.8 32.2,7.8" />
    <node id="n0_2" x="80" y="0" type="priority" shape="72.2,-3.2 87.8,-3.2 87.8,7.8 72.2,7.8" />
    <node id="n0_3" x="120" y="0" type="priority" shape="112.2,-3.2 123.2,-3.2 123.2,7.8 112.2,7.8" />
    <node id="n1_0" x="0" y="21.5" type="priority" shape="-7.8,13.7 7.8,13.7 7.8,29.3 -7.8,29.3" />
    <node id="n1_1" x="40" y="21.5" type="allway_stop" shape="32.2,13.7 47.8,13.7 47.8,29.3 32.2,29.3" />
    <node id="n1_2" x="80" y="21.5" type="priority" shape="72.2,13.7 87.8,13.7 87.8,29.3 72.2,29.3" />
    <node id="n1_3" x="120" y="21.5" type="priority" shape="112.2,13.7 123.2,13.7 123.2,29.3 112.2,29.3" />
    <node id="n2_0" x="0" y="43" type="priority" shape="-3.2,35.2 7.8,35.2 7.8,50.8 -3.2,50.8" />
    <node id="n2_1" x="40" y="43" type="priority" shape="32.2,35.2 47.8,35.2 47.8,50.8 32.2,50.8" />
    <node id="n2_2" x="80" y="43" type="priority" shape="72.2,35.2 87.8,35.2 87.8,50.8 72.2,50.8" />
    <node id="n2_3" x="120" y="43" type="priority" shape="112.2,35.2 123.2,35.2 123.2,50.8 112.2,50.8" />
    <node id="n3_0" x="0" y="64.5" type="priority" shape="-3.2,56.7 7.8,56.7 7.8,67.7 -3.2,67.7" />
    <node id="n3_1" x="40" y="64.5" type="priority" shape="32.2,56.7 47.8,56.7 47.8,67.7 32.2,67.7" />
    <node id="n3_2" x="80" y="64.5" type="priority" shape="72.2,56.7 87.8,56.7 87.8,67.7 72.2,67.7" />
    <node id="n3_3" x="120" y="64.5" type="priority" shape="112.2,56.7 123.2,56.7 123.2,67.7 112.2,67.7" />
    <node id="entry" x="-40" y="21.5" type="dead_end" />
</nodes>
