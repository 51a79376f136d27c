<?xml version="1.0" encoding="UTF-8"?>
<types>
    <type id="perimeter" numLanes="1" priority="2" speed="4.167" width="3.2" />
    <type id="entry" numLanes="1" priority="2" speed="4.167" width="3.2" />
    <type id="aisle" numLanes="1" priority="1" speed="4.167" width="3.2" />
    <type id="cross" numLanes="1" priority="1" speed="4.167" width="3.2" />
</types>
