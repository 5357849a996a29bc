#!/usr/bin/env bash
# Makes the DDS Security files of a cbtrl run (docs/security.md): a CA, one
# certificate and key per role (learner, feasibility, actor, launcher), the
# governance (every domain 0-232: only authenticated participants join; every
# topic's discovery and data encrypted, reads and writes access-controlled) and
# each role's permissions, all signed by the CA (S/MIME). Roles may write only:
#   actor        cbtrl/transitions, cbtrl/stats
#   learner      cbtrl/weights (policies, kept estimators), cbtrl/control, cbtrl/stats
#   feasibility  cbtrl/weights (estimators), cbtrl/stats
#   launcher     nothing (it reads statistics and control for its view)
# Usage: bash scripts/make-certs.sh DIR [DAYS=3650]
# Then: cbtrl launch CONFIG --security DIR (every process gets its role's files).
# DIR/ca_key.pem signs everything: keep it off the cluster's nodes.
set -euo pipefail
dir=${1:?usage: make-certs.sh DIR [DAYS]}
days=${2:-3650}
mkdir -p "$dir"
cd "$dir"
umask 077

openssl ecparam -name prime256v1 -genkey -noout -out ca_key.pem
openssl req -x509 -new -key ca_key.pem -out ca.pem -days "$days" -sha256 -subj "/C=SE/O=cbtrl/CN=cbtrl CA" 2>/dev/null

start=$(date -u +%Y-%m-%dT%H:%M:%S)
end=$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)

cat > governance.xml <<'EOF'
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>false</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
openssl smime -sign -in governance.xml -text -out governance.p7s -signer ca.pem -inkey ca_key.pem

# topics "a b" as one <topics> list
topics() {
  echo "<topics>"
  for t in "$@"; do echo "  <topic>$t</topic>"; done
  echo "</topics><partitions><partition>cbtrl-run:*</partition></partitions>"
}

permissions() {  # role, then "publish:topic ..." and "subscribe:topic ..." lists
  local role=$1 publish=$2 subscribe=$3
  {
    cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <permissions>
    <grant name="cbtrl-$role">
      <subject_name>CN=$role,O=cbtrl,C=SE</subject_name>
      <validity><not_before>$start</not_before><not_after>$end</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>232</max></id_range></domains>
EOF
    if [[ -n $publish ]]; then echo "<publish>"; topics $publish; echo "</publish>"; fi
    if [[ -n $subscribe ]]; then echo "<subscribe>"; topics $subscribe; echo "</subscribe>"; fi
    cat <<EOF
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  } > "permissions_$role.xml"
  openssl smime -sign -in "permissions_$role.xml" -text -out "permissions_$role.p7s" -signer ca.pem -inkey ca_key.pem
}

for role in learner feasibility actor launcher; do
  openssl ecparam -name prime256v1 -genkey -noout -out "${role}_key.pem"
  openssl req -new -key "${role}_key.pem" -out "$role.csr" -subj "/C=SE/O=cbtrl/CN=$role" 2>/dev/null
  openssl x509 -req -in "$role.csr" -CA ca.pem -CAkey ca_key.pem -CAcreateserial -out "${role}_cert.pem" -days "$days" -sha256 2>/dev/null
  rm "$role.csr"
done
rm -f ca.srl

all="cbtrl/transitions cbtrl/weights cbtrl/control cbtrl/stats"
permissions actor "cbtrl/transitions cbtrl/stats" "cbtrl/weights cbtrl/control"
permissions learner "cbtrl/weights cbtrl/control cbtrl/stats" "cbtrl/transitions cbtrl/weights cbtrl/stats"
permissions feasibility "cbtrl/weights cbtrl/stats" "cbtrl/transitions cbtrl/weights cbtrl/control cbtrl/stats"
permissions launcher "" "$all"
echo "make-certs: $(pwd): CA, governance and the learner, feasibility, actor and launcher credentials (valid $days days)"
