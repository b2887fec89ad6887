<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Cyclone DDS configuration of tissuetrack (node and console), Cyclone 0.10.

  Default: both on one machine over loopback, unicast discovery, no multicast. This works on any
  Linux host (also in containers without a multicast route) and keeps the traffic off the network.

  Operating room (node and console on different machines): use cyclonedds-or-multicast.xml or
  cyclonedds-or-unicast.xml instead (docs/deployment.md, "Two hosts on the OR network").
  CYCLONEDDS_URI, when set, replaces this file (Cyclone's own convention).
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <!-- Loopback MTU is 64 KiB: big messages mean fewer fragments for a 20k-vertex surface. -->
      <MaxMessageSize>65000B</MaxMessageSize>
    </General>
    <Discovery>
      <!-- Unicast discovery probes the ports of participant indices 0..MaxAutoParticipantIndex. -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <Internal>
      <!-- A 20k-vertex DeformedSurface is 320 KB: ask for room for a few (the kernel may cap it at net.core.rmem_max).
           CameraImage (on by default, publish.yaml camera_image) adds a 320x240 JPEG of about 10 KB at 10 Hz, BEST_EFFORT like the surface. -->
      <SocketReceiveBufferSize max="2MB"/>
    </Internal>
  </Domain>
</CycloneDDS>
