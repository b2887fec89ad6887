<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Cyclone DDS configuration for node and console on two hosts of the OR network, Cyclone 0.10:
  discovery by SPDP multicast (239.255.0.1), data by unicast. Use it where the OR VLAN passes
  multicast (IGMP snooping on the switch is fine); otherwise use cyclonedds-or-unicast.xml.

  Select it with `publish.cyclonedds_config: cyclonedds-or-multicast.xml` or CYCLONEDDS_URI, and set
  in the environment of `tissuetrack run` and `tissuetrack console` (Cyclone expands ${VAR}):
    TISSUETRACK_DDS_INTERFACE   name of this host's OR network interface (e.g. eth1)
  For the service: a line `TISSUETRACK_DDS_INTERFACE=eth1` in /etc/default/tissuetrack-node.
  See docs/deployment.md, "Two hosts on the OR network".
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <!-- By name, not address: the OR address may come from DHCP. Unset: Cyclone stops and names this line. -->
        <NetworkInterface name="${TISSUETRACK_DDS_INTERFACE:?unset: the OR network interface (e.g. eth1). }"/>
      </Interfaces>
      <!-- Multicast for participant discovery only: data goes unicast, so a console that is not
           subscribed never receives the 320 KB surfaces. -->
      <AllowMulticast>spdp</AllowMulticast>
    </General>
    <Internal>
      <!-- A 20k-vertex DeformedSurface is 320 KB: ask for room for a few (the kernel may cap it at net.core.rmem_max).
           CameraImage (on by default, publish.yaml camera_image) adds a 320x240 JPEG of about 10 KB at 10 Hz, BEST_EFFORT like the surface. -->
      <SocketReceiveBufferSize max="2MB"/>
    </Internal>
  </Domain>
</CycloneDDS>
