#!/usr/bin/env bash
# Makes the DDS Security PKI of one tissuetrack installation (OpenSSL CLI, Debian package openssl):
#   an identity CA and a permissions CA, an ECDSA P-256 certificate and key per participant,
#   governance and permissions documents signed (S/MIME) by the permissions CA, and one directory
#   per participant with everything that participant needs, ready to install on its host.
#
#   deploy/security/make-pki.sh [--days N] [--console NAME]... [--domains MIN-MAX]
#                               [--install-dir PATH] [--expired] DIR
#
#   --days N          validity of the certificates and permission grants from now (default 365)
#   --console NAME    a console participant (repeatable; default one named "console")
#   --domains MIN-MAX DDS domain ids the governance and permissions cover (default 0-230)
#   --install-dir P   where each participant's directory is installed on its host; written into its
#                     security.xml (default: DIR/<participant> itself, for a run on this machine)
#   --expired         also make participant "expired-node": node permissions, certificate already
#                     expired (for tests of the refusal at start)
#
# DIR afterwards:
#   private/                 CA keys and the CA database: keep offline, never install
#   identity_ca.pem permissions_ca.pem governance.xml permissions.xml (the unsigned documents)
#   <participant>/           identity.pem identity.key identity_ca.pem permissions_ca.pem
#                            governance.p7s permissions.p7s security.xml  (what goes on the host)
# Least privilege: the node may only publish the tissuetrack/v1/* topics, a console only subscribe.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
template=$here/../../config/cyclonedds-security.xml
[ -f "$template" ] || template=/etc/tissuetrack/cyclonedds-security.xml

die() { echo "make-pki.sh: $*" >&2; exit 2; }

days=365
consoles=()
domains=0-230
install_dir=
expired=0
while [ $# -gt 1 ]; do
  case $1 in
    --days) days=$2; shift 2 ;;
    --console) consoles+=("$2"); shift 2 ;;
    --domains) domains=$2; shift 2 ;;
    --install-dir) install_dir=$2; shift 2 ;;
    --expired) expired=1; shift ;;
    *) die "unknown option '$1' (see the head of this script)" ;;
  esac
done
[ $# -eq 1 ] || die "usage: make-pki.sh [--days N] [--console NAME]... [--domains MIN-MAX] [--install-dir PATH] [--expired] DIR"
dir=$1
[[ $days =~ ^[1-9][0-9]*$ ]] || die "--days: expected a whole number of days >= 1, got '$days'"
[[ $domains =~ ^([0-9]+)-([0-9]+)$ ]] || die "--domains: expected MIN-MAX (e.g. 0-230), got '$domains'"
dmin=${BASH_REMATCH[1]} dmax=${BASH_REMATCH[2]}
[ "$dmin" -le "$dmax" ] && [ "$dmax" -le 230 ] || die "--domains: expected 0 <= MIN <= MAX <= 230, got '$domains'"
[ ${#consoles[@]} -gt 0 ] || consoles=(console)
for n in "${consoles[@]}"; do
  [[ $n =~ ^[a-z0-9][a-z0-9-]*$ ]] || die "--console: expected lower-case letters, digits and '-', got '$n'"
done
command -v openssl >/dev/null || die "openssl not found (apt-get install openssl)"
[ -f "$template" ] || die "$template: no such file (the security profile template)"

mkdir -p "$dir/private"
dir=$(cd "$dir" && pwd)
chmod 700 "$dir/private"
ca_db=$dir/private/ca
mkdir -p "$ca_db"
: > "$ca_db/index.txt"
[ -f "$ca_db/serial" ] || echo 1000 > "$ca_db/serial"
subject() { echo "/O=tissuetrack/CN=tissuetrack-$1"; }
# The same subject as the permissions file spells it (RFC 4514 order: most specific first).
grant_subject() { echo "CN=tissuetrack-$1,O=tissuetrack"; }
ymd() { date -u -d "$1" +%Y%m%d%H%M%SZ; }
iso() { date -u -d "$1" +%Y-%m-%dT%H:%M:%S; }

cat > "$ca_db/openssl.cnf" <<EOF
[ ca ]
default_ca = tt
[ tt ]
database = $ca_db/index.txt
serial = $ca_db/serial
new_certs_dir = $ca_db
default_md = sha256
policy = anything
unique_subject = no
copy_extensions = none
[ anything ]
organizationName = supplied
commonName = supplied
[ ca_ext ]
basicConstraints = critical, CA:true
keyUsage = critical, keyCertSign, cRLSign, digitalSignature  # digitalSignature: the permissions CA signs the documents itself
subjectKeyIdentifier = hash
[ leaf_ext ]
basicConstraints = critical, CA:false
keyUsage = critical, digitalSignature, keyAgreement
subjectKeyIdentifier = hash
authorityKeyIdentifier = keyid
EOF

new_key() { openssl genpkey -quiet -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$1"; chmod 600 "$1"; }

# new_ca NAME: self-signed CA certificate DIR/NAME.pem, key in private/.
new_ca() {
  local name=$1 key=$dir/private/$1.key
  new_key "$key"
  openssl req -new -key "$key" -subj "/O=tissuetrack/CN=tissuetrack $name" -out "$ca_db/$name.csr"
  openssl ca -batch -notext -config "$ca_db/openssl.cnf" -selfsign -keyfile "$key" -extensions ca_ext \
    -days "$days" -in "$ca_db/$name.csr" -out "$dir/$name.pem" 2>/dev/null
}

# new_identity NAME [START END]: participant certificate signed by the identity CA.
new_identity() {
  local name=$1 out=$dir/$1 validity=(-days "$days")
  [ $# -eq 3 ] && validity=(-startdate "$2" -enddate "$3")
  mkdir -p "$out"
  new_key "$out/identity.key"
  openssl req -new -key "$out/identity.key" -subj "$(subject "$name")" -out "$ca_db/$name.csr"
  openssl ca -batch -notext -config "$ca_db/openssl.cnf" -cert "$dir/identity_ca.pem" \
    -keyfile "$dir/private/identity_ca.key" -extensions leaf_ext "${validity[@]}" \
    -in "$ca_db/$name.csr" -out "$out/identity.pem" 2>/dev/null
}

domains_xml="<domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>"
topics_xml="<topics><topic>tissuetrack/v1/*</topic></topics>"

# grant NAME publish|subscribe: what one participant may do, nothing else (default DENY).
grant() {
  cat <<EOF
    <grant name="tissuetrack-$1">
      <subject_name>$(grant_subject "$1")</subject_name>
      <validity><not_before>$(iso now)</not_before><not_after>$(iso "+$days days")</not_after></validity>
      <allow_rule>
        $domains_xml
        <$2>$topics_xml</$2>
      </allow_rule>
      <default>DENY</default>
    </grant>
EOF
}

write_governance() {
  cat > "$dir/governance.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- tissuetrack DDS Security governance: authenticated participants only, discovery and liveliness
     encrypted, topic payloads encrypted and submessages signed; see docs/decisions/0353. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      $domains_xml
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <!-- Every topic, tissuetrack/v1/* and any other: the permissions decide who may use it. -->
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>SIGN</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
}

write_permissions() {
  {
    cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- tissuetrack DDS Security permissions: the node publishes, consoles subscribe (least privilege). -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
EOF
    grant node publish
    if [ "$expired" -eq 1 ]; then grant expired-node publish; fi
    for c in "${consoles[@]}"; do grant "$c" subscribe; done
    echo "  </permissions>"
    echo "</dds>"
  } > "$dir/permissions.xml"
}

sign() {
  openssl smime -sign -text -in "$dir/$1.xml" -out "$dir/private/$1.p7s" \
    -signer "$dir/permissions_ca.pem" -inkey "$dir/private/permissions_ca.key"
}

# install_files NAME: what the participant's host needs, and its security.xml.
install_files() {
  local out=$dir/$1 at=${install_dir:-$dir/$1}
  cp "$dir/identity_ca.pem" "$dir/permissions_ca.pem" "$dir/private/governance.p7s" "$dir/private/permissions.p7s" "$out/"
  sed "s|@DIR@|$at|g" "$template" > "$out/security.xml"
  chmod 644 "$out"/*.pem "$out"/*.p7s "$out/security.xml"
}

umask 077
new_ca identity_ca
new_ca permissions_ca
participants=(node "${consoles[@]}")
for p in "${participants[@]}"; do new_identity "$p"; done
if [ "$expired" -eq 1 ]; then
  new_identity expired-node "$(ymd '-2 days')" "$(ymd '-1 day')"
  participants+=(expired-node)
fi
write_governance
write_permissions
sign governance
sign permissions
for p in "${participants[@]}"; do install_files "$p"; done
chmod 644 "$dir"/*.pem "$dir"/*.xml
rm -f "$ca_db"/*.csr
echo "make-pki.sh: PKI in $dir for ${participants[*]} (valid $days days, domains $dmin-$dmax)"
