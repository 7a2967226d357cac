<?xml version="1.0" encoding="UTF-8"?>
<!-- Loopback-only Cyclone DDS config for nik's interop tests: no multicast, only lo,
     unicast discovery to 127.0.0.1 (participant indices 0..MaxAutoParticipantIndex). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
