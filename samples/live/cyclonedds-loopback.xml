<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS on the loopback interface only: discovery by unicast to
     127.0.0.1 (no multicast), no traffic on any other interface. A sample
     larger than 17 MiB (the station takes JPEGs up to 16 MiB) is discarded
     by DDS before it is reassembled for a reader. The live link's tests and
     scripts/live-demo use it (CYCLONEDDS_URI). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo" multicast="false"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>
      <Peers>
        <Peer Address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <Internal>
      <MaxSampleSize>17MiB</MaxSampleSize>
    </Internal>
  </Domain>
</CycloneDDS>
