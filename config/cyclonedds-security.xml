<?xml version="1.0" encoding="UTF-8" ?>
<!--
  DDS Security profile of tissuetrack: a Cyclone configuration fragment that loads the
  authentication, access control and cryptography plugins of Debian's Cyclone DDS 0.10.2.

  A template: deploy/security/make-pki.sh fills in @DIR@ (where the participant's files are
  installed) and writes DIR/<participant>/security.xml. Cyclone merges it with the network settings
  of cyclonedds.xml when both are listed, in this order, in publish.cyclonedds_config
  ("cyclonedds.xml,dds-security/security.xml") or in CYCLONEDDS_URI
  ("file:///etc/tissuetrack/cyclonedds.xml,file:///etc/tissuetrack/dds-security/security.xml").
  See docs/deployment.md, "DDS Security", and docs/decisions/0353-dds-security.md.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <Security>
      <Authentication>
        <Library path="/usr/lib/x86_64-linux-gnu/libddsc0debian/libdds_security_auth.so"
                 initFunction="init_authentication" finalizeFunction="finalize_authentication"/>
        <IdentityCA>file:@DIR@/identity_ca.pem</IdentityCA>
        <IdentityCertificate>file:@DIR@/identity.pem</IdentityCertificate>
        <PrivateKey>file:@DIR@/identity.key</PrivateKey>
      </Authentication>
      <AccessControl>
        <Library path="/usr/lib/x86_64-linux-gnu/libddsc0debian/libdds_security_ac.so"
                 initFunction="init_access_control" finalizeFunction="finalize_access_control"/>
        <PermissionsCA>file:@DIR@/permissions_ca.pem</PermissionsCA>
        <Governance>file:@DIR@/governance.p7s</Governance>
        <Permissions>file:@DIR@/permissions.p7s</Permissions>
      </AccessControl>
      <Cryptographic>
        <Library path="/usr/lib/x86_64-linux-gnu/libddsc0debian/libdds_security_crypto.so"
                 initFunction="init_crypto" finalizeFunction="finalize_crypto"/>
      </Cryptographic>
    </Security>
  </Domain>
</CycloneDDS>
