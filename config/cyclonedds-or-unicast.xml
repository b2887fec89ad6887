<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Cyclone DDS configuration for node and console on two hosts of the OR network, Cyclone 0.10:
  no multicast at all, each side names the other as a unicast peer. Use it where the OR VLAN does
  not pass multicast; where it does, cyclonedds-or-multicast.xml needs no peer addresses.

  Select it with `publish.cyclonedds_config: cyclonedds-or-unicast.xml` or CYCLONEDDS_URI, and set
  in the environment of `tissuetrack run` and `tissuetrack console` (Cyclone expands ${VAR}):
    TISSUETRACK_DDS_INTERFACE   name of this host's OR network interface (e.g. eth1)
    TISSUETRACK_DDS_PEER        address of the other host: the console's on the node, the node's
                                on the console (more consoles: add Peer lines)
  For the service: both as lines of /etc/default/tissuetrack-node.
  See docs/deployment.md, "Two hosts on the OR network".
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <!-- By name, not address: the OR address may come from DHCP. Unset: Cyclone stops and names this line. -->
        <NetworkInterface name="${TISSUETRACK_DDS_INTERFACE:?unset: the OR network interface (e.g. eth1). }"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <!-- Without multicast a peer is found by probing the unicast ports of participant indices
           0..MaxAutoParticipantIndex on its address: each participant takes the first free index. -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>9</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="${TISSUETRACK_DDS_PEER:?unset: the address of the other host. }"/>
      </Peers>
    </Discovery>
    <Internal>
      <!-- A 20k-vertex DeformedSurface is 320 KB: ask for room for a few (the kernel may cap it at net.core.rmem_max).
           CameraImage (on by default, publish.yaml camera_image) adds a 320x240 JPEG of about 10 KB at 10 Hz, BEST_EFFORT like the surface. -->
      <SocketReceiveBufferSize max="2MB"/>
    </Internal>
  </Domain>
</CycloneDDS>
