#!/usr/bin/env bash
# Makes an SROS2 keystore for the two nodes with openssl, laid out as
# `ros2 security create_keystore` / `create_enclave` lay one out:
#   DIR/public/ca.cert.pem, DIR/private/ca.key.pem     one CA (identity and
#                                                      permissions)
#   DIR/enclaves/governance.p7s                        the domain's rules
#   DIR/enclaves/ground_control/, DIR/enclaves/fleet_sim/
#     cert.pem key.pem identity_ca.cert.pem permissions_ca.cert.pem
#     governance.p7s permissions.xml permissions.p7s
# The governance encrypts discovery, liveliness and every topic's data and
# admits no unauthenticated participant; the permissions let only the
# ground_control enclave publish /uavK/cmd, and only fleet_sim publish the
# UAV states, /fleet/status, /fleet/constants, /users and /clock; both
# publish their log and /diagnostics.
#
# Usage: bringup/keystore.sh DIR [DOMAIN_MAX]   (domains 0..DOMAIN_MAX, 232)
# Then run each node with
#   ROS_SECURITY_ENABLE=true ROS_SECURITY_STRATEGY=Enforce ROS_SECURITY_KEYSTORE=DIR \
#   uavreg ground-control … --ros-args --enclave /ground_control
# (fleet_sim: --enclave /fleet_sim).
set -euo pipefail
if [ $# -lt 1 ]; then
  echo "usage: bringup/keystore.sh DIR [DOMAIN_MAX]" >&2
  exit 2
fi
dir=$1
max=${2:-232}
if ! command -v openssl >/dev/null 2>&1; then
  echo "keystore: openssl is needed" >&2
  exit 1
fi
if [ -e "$dir/enclaves" ]; then
  echo "keystore: $dir already holds a keystore; choose a new folder" >&2
  exit 1
fi
quiet() { # runs a command, showing its stderr only when it fails
  local err
  if ! err=$("$@" 2>&1 >/dev/null); then
    echo "keystore: $1 failed: $err" >&2
    exit 1
  fi
}

mkdir -p "$dir/public" "$dir/private" "$dir/enclaves"
ca_key=$dir/private/ca.key.pem
ca_cert=$dir/public/ca.cert.pem
quiet openssl ecparam -name prime256v1 -out "$dir/private/ec.pem"
quiet openssl req -x509 -newkey "param:$dir/private/ec.pem" -nodes -keyout "$ca_key" \
  -out "$ca_cert" -days 3650 -subj "/CN=uavreg_keystore_ca"

sign() { # in.xml out.p7s
  quiet openssl smime -sign -in "$1" -text -out "$2" -signer "$ca_cert" -inkey "$ca_key"
}

cat > "$dir/enclaves/governance.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
  xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>$max</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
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
sign "$dir/enclaves/governance.xml" "$dir/enclaves/governance.p7s"

# The topics every node uses: its log, parameters and graph information.
common_pub='<topic>rt/rosout</topic><topic>rt/diagnostics</topic><topic>rt/parameter_events</topic><topic>ros_discovery_info</topic><topic>rr/*</topic>'
common_sub='<topic>rt/parameter_events</topic><topic>ros_discovery_info</topic><topic>rq/*</topic><topic>rt/clock</topic>'

enclave() { # name publish-topics subscribe-topics
  local name=$1 pub=$2 sub=$3 e=$dir/enclaves/$1
  mkdir -p "$e"
  # The subject is the enclave's name, as SROS2 writes it (CN=/name).
  quiet openssl req -newkey "param:$dir/private/ec.pem" -nodes -keyout "$e/key.pem" \
    -out "$e/req.pem" -subj "/CN=\\/$name"
  quiet openssl x509 -req -days 3650 -in "$e/req.pem" -CA "$ca_cert" -CAkey "$ca_key" \
    -out "$e/cert.pem" -set_serial "$RANDOM$RANDOM"
  rm "$e/req.pem"
  cp "$ca_cert" "$e/identity_ca.cert.pem"
  cp "$ca_cert" "$e/permissions_ca.cert.pem"
  cp "$dir/enclaves/governance.p7s" "$e/governance.p7s"
  cat > "$e/permissions.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
  xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="/$name">
      <subject_name>CN=/$name</subject_name>
      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2100-01-01T00:00:00</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>$max</max></id_range></domains>
        <publish><topics>$common_pub$pub</topics></publish>
        <subscribe><topics>$common_sub$sub</topics></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  sign "$e/permissions.xml" "$e/permissions.p7s"
}

states='<topic>rt/*/pose</topic><topic>rt/*/battery</topic><topic>rt/*/altitude</topic><topic>rt/fleet/status</topic><topic>rt/fleet/constants</topic><topic>rt/users</topic>'
# ground_control reads /diagnostics: the fleet's says whose commands it takes.
enclave ground_control '<topic>rt/*/cmd</topic><topic>rt/ground_control/transition_event</topic>' "$states<topic>rt/diagnostics</topic>"
enclave fleet_sim "$states<topic>rt/clock</topic><topic>rt/fleet/markers</topic>" '<topic>rt/*/cmd</topic>'
echo "keystore: $dir (enclaves /ground_control, /fleet_sim)"
