<?xml version="1.0" encoding="UTF-8"?>
<!--
  Cyclone DDS (0.10) configuration for vorex on one host: the daemon vorexd and its robots (or
  the simulated fleet) on the loopback interface only, nothing on any other network.

  Use it with `vorexd --dds-domain N` through DdsTransportOptions::cyclone_config /
  DdsLinkOptions::cyclone_config ("file:///path/to/cyclonedds-loopback.xml"), or for any
  Cyclone program (ROS 2 with rmw_cyclonedds_cpp too) with
  CYCLONEDDS_URI=file:///path/to/cyclonedds-loopback.xml. It applies to every domain id.

  - Interface lo only. Linux's lo has no MULTICAST flag, so Cyclone would not use multicast on
    it anyway: AllowMulticast is false and discovery is unicast, to the peer 127.0.0.1.
  - Unicast discovery needs fixed ports, hence ParticipantIndex auto: each process that joins
    the domain takes the first free index (one per process, however many DomainParticipants it
    has), and SPDP is sent to the ports of indices 0 .. MaxAutoParticipantIndex on the peer.
    Cyclone's default MaxAutoParticipantIndex is 9: the 11th process on the domain would fail
    with "Failed to find a free participant index". 100 leaves room for a fleet of 64 robot
    processes, the daemon and tools (ports stay inside the domain's block of 250: the last
    index, 100, uses ports 7400 + 250 * domain + 10 + 2 * 100 (+1); the block allows 119).
-->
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
      <MaxAutoParticipantIndex>100</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
