#!/usr/bin/env bash
# Makes everything a DDS-Security rqf run needs, with openssl only:
#   OUTDIR/ca.pem, ca.key                  the CA (ECDSA P-256); it signs the identities AND the
#                                          governance/permissions documents (identity CA = permissions CA)
#   OUTDIR/<role>.pem, <role>.key          one identity per role (CN=rqf-<role>), signed by the CA
#   OUTDIR/governance.xml, governance.p7s  the domain rules, S/MIME-signed: encrypt everything, no
#                                          unauthenticated participant, join access control on
#   OUTDIR/permissions-<role>.xml / .p7s   what each role may publish and subscribe, S/MIME-signed
#   OUTDIR/<role>.xml                      a Fast DDS profile (participant "rqf.<role>") for
#                                          --dds-profile OUTDIR/<role>.xml: TCP (the learner listens, the
#                                          others connect) or UDP only, the learner's host as initial peer,
#                                          the dds.sec.* properties with file:/// URIs
#
# Discovery: a secure run does not use the discovery server. Fast DDS 2.9 cannot run one with security
# (secure discovery servers came in later releases): with whole-message protection the server aborts
# (assertion in SecurityManager::encode_rtps_message), without it the clients authenticate but never
# exchange keys ("Security manager returns an error" for the secure liveliness endpoints, then "No key
# material yet" forever). The profiles use simple discovery instead, with the learner's
# host as unicast initial peer (so no multicast is needed across hosts); multicast still works on a LAN.
# Roles and their permissions (topic names carry the run's prefix, e.g. rqf_smoke/params, hence the
# leading '*' of each rule):
#   learner   publish params, control, status, command_reply; subscribe transitions, episodes, status, command,
#             control (at its start it listens for another run's live learner on the same domain and prefix)
#   actor     publish transitions, episodes, status; subscribe params, control
#   recorder  subscribe transitions, episodes, params, control, status, command; publish nothing
#   operator  publish command (rqf-ctl: live control of the learner); subscribe command_reply, control
#
# Usage: deploy/security/make-pki.sh OUTDIR [--learner-host IP] [--deny-role NAME]...
#                                           [--days N] [--org NAME]
#   --learner-host IP   the learner host's IPv4 address, the initial peer of every profile (default
#                       127.0.0.1). Secure processes take discovery from the profile: do not give them
#                       --discovery-server / RQF_DISCOVERY_SERVER
#   --deny-role NAME    also makes an identity NAME whose permissions allow nothing (tests, or to enrol a
#                       host before deciding its role)
#   --days N            validity of the certificates and permissions (default 365)
#   --org NAME          the O= of every subject (default rqf)
#   --transport T       tcp (default) or udp: the profiles' transport. tcp: the learner listens on
#                       --tcp-port (default 5100) and every other role connects to it; TCP repairs a lost frame
#                       by retransmitting that segment, where UDP loses the whole datagram it belonged to
#                       (measured: docs/BENCHMARKS.md, "The secure transport under loss"; tcp was as fast or
#                       faster on a clean link too). udp keeps whole-message protection (see governance)
#   --max-message-size B  the UDP transport's maxMessageSize in the profiles (default 16384; the handshake
#                       needs one message of ~4 KB, see transport_xml below)
# The private keys are written mode 0600. Rerunning on the same OUTDIR replaces everything (a new CA).
set -euo pipefail

usage() { sed -n '2,38p' "$0"; }

outdir=""
learner_host="127.0.0.1"
days=365
org="rqf"
max_message_size=16384
transport=tcp
tcp_port=5100
deny_roles=()
while [ $# -gt 0 ]; do
  case "$1" in
    --learner-host) learner_host="${2:?--learner-host needs an IPv4 address}"; shift 2 ;;
    --deny-role) deny_roles+=("${2:?--deny-role needs a name}"); shift 2 ;;
    --days) days="${2:?--days needs a number}"; shift 2 ;;
    --org) org="${2:?--org needs a name}"; shift 2 ;;
    --max-message-size) max_message_size="${2:?--max-message-size needs a byte count}"; shift 2 ;;
    --transport) transport="${2:?--transport needs udp or tcp}"; shift 2 ;;
    --tcp-port) tcp_port="${2:?--tcp-port needs a port}"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    -*) echo "make-pki: unknown option '$1' (see --help)" >&2; exit 2 ;;
    *)
      if [ -n "$outdir" ]; then echo "make-pki: one OUTDIR only, got '$outdir' and '$1'" >&2; exit 2; fi
      outdir="$1"; shift ;;
  esac
done
if [ -z "$outdir" ]; then usage >&2; exit 2; fi
case "$transport" in udp|tcp) ;; *) echo "make-pki: --transport must be udp or tcp, got '$transport'" >&2; exit 2 ;; esac
if ! [[ "$max_message_size" =~ ^[0-9]+$ ]] || [ "$max_message_size" -lt 1472 ]; then
  echo "make-pki: --max-message-size must be a byte count >= 1472, got '$max_message_size'" >&2; exit 2
fi
if ! [[ "$tcp_port" =~ ^[0-9]+$ ]] || [ "$tcp_port" -lt 1 ] || [ "$tcp_port" -gt 65535 ]; then
  echo "make-pki: --tcp-port must be 1..65535, got '$tcp_port'" >&2; exit 2
fi
if ! [[ "$learner_host" =~ ^[0-9]+\.[0-9]+\.[0-9]+\.[0-9]+$ ]]; then
  echo "make-pki: --learner-host must be an IPv4 address like 192.0.2.10, got '$learner_host'" >&2; exit 2
fi
if ! [[ "$days" =~ ^[0-9]+$ ]] || [ "$days" -lt 1 ]; then
  echo "make-pki: --days must be a positive number, got '$days'" >&2; exit 2
fi
for name in "${deny_roles[@]}"; do
  if ! [[ "$name" =~ ^[a-z][a-z0-9_-]*$ ]]; then
    echo "make-pki: --deny-role name must be lower-case letters, digits, _ or -, got '$name'" >&2; exit 2
  fi
done
command -v openssl >/dev/null || { echo "make-pki: openssl not found (deploy/setup.sh installs it)" >&2; exit 1; }

mkdir -p "$outdir"
outdir="$(cd "$outdir" && pwd)"  # file:/// URIs must be absolute
umask 077
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# Validity window of the permissions, UTC, in the schema's dateTime form.
not_before="$(date -u -d '-1 day' +%Y-%m-%dT%H:%M:%S)"
not_after="$(date -u -d "+${days} days" +%Y-%m-%dT%H:%M:%S)"

# --- CA --------------------------------------------------------------------------------------------
# No keyUsage extension: the CA also signs governance and permissions as an S/MIME signer, which a
# keyCertSign-only CA may not ("unsuitable certificate purpose").
openssl ecparam -name prime256v1 -genkey -noout -out "$outdir/ca.key"
openssl req -x509 -new -key "$outdir/ca.key" -sha256 -days "$days" -subj "/C=XX/O=${org}/CN=${org} CA" \
  -addext "basicConstraints=critical,CA:TRUE" -out "$outdir/ca.pem" 2>/dev/null
chmod 0644 "$outdir/ca.pem"  # ca.key stays 0600 and belongs on no rqf host: it can enrol anyone

# --- identities -------------------------------------------------------------------------------------
make_identity() {  # role
  local role="$1"
  openssl ecparam -name prime256v1 -genkey -noout -out "$outdir/$role.key"
  openssl req -new -key "$outdir/$role.key" -subj "/C=XX/O=${org}/CN=rqf-${role}" -out "$work/$role.csr"
  printf 'basicConstraints=CA:FALSE\nkeyUsage=critical,digitalSignature,keyAgreement\n' >"$work/$role.ext"
  openssl x509 -req -in "$work/$role.csr" -CA "$outdir/ca.pem" -CAkey "$outdir/ca.key" -CAcreateserial \
    -CAserial "$work/ca.srl" -days "$days" -sha256 -extfile "$work/$role.ext" -out "$outdir/$role.pem" 2>/dev/null
  chmod 0644 "$outdir/$role.pem"
}

# S/MIME-sign an XML document with the CA (the permissions CA of the profiles), text mode as DDS-Security
# expects.
sign() {  # in.xml out.p7s
  openssl smime -sign -in "$1" -text -out "$2" -signer "$outdir/ca.pem" -inkey "$outdir/ca.key"
  chmod 0644 "$1" "$2"
}

# --- governance ------------------------------------------------------------------------------------
# Whole-message (RTPS) protection over UDP. Over TCP it is off: Fast DDS 2.9 with TCP and rtps_protection
# ENCRYPT aborts the learner now and then (an assertion in SecurityManager::encode_rtps_message, 2 of 4
# runs in network namespaces), so every submessage (discovery, liveliness, topic metadata) and every payload
# is encrypted instead, and only the RTPS header (the participants' GUID prefixes) travels in clear.
rtps_protection=ENCRYPT
[ "$transport" = tcp ] && rtps_protection=NONE
cat >"$outdir/governance.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- rqf domain governance: only authenticated participants whose permissions admit them join; all
     traffic (discovery, liveliness, topic metadata and data; whole RTPS messages: $rtps_protection) is
     encrypted. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>$rtps_protection</rtps_protection_kind>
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
sign "$outdir/governance.xml" "$outdir/governance.p7s"

# --- permissions -----------------------------------------------------------------------------------
topics_xml() {  # kind topic...   ->  <publish>/<subscribe> block, or nothing without topics
  local kind="$1"; shift
  [ $# -eq 0 ] && return 0
  printf '        <%s>\n          <topics>\n' "$kind"
  local t
  for t in "$@"; do printf '            <topic>%s</topic>\n' "$t"; done
  printf '          </topics>\n        </%s>\n' "$kind"
}

# The subject exactly as the certificate has it, in RFC 2253 order (CN first): Fast DDS compares the two
# and a mismatch fails participant creation with no hint why.
subject_of() { openssl x509 -in "$1" -noout -subject -nameopt RFC2253 | sed 's/^subject=//'; }

make_permissions() {  # role "publish topics" "subscribe topics"
  local role="$1" pub="$2" sub="$3" rules
  local -
  set -f  # the topic patterns ('*params') are words to split, not globs to expand
  # shellcheck disable=SC2086
  rules="$(topics_xml publish $pub; topics_xml subscribe $sub)"  # empty: no allow rule, nothing admitted
  {
    cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- rqf permissions of role '$role' (subject from $role.pem). -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="rqf-$role">
      <subject_name>$(subject_of "$outdir/$role.pem")</subject_name>
      <validity>
        <not_before>$not_before</not_before>
        <not_after>$not_after</not_after>
      </validity>
EOF
    if [ -n "$rules" ]; then
      printf '      <allow_rule>\n        <domains><id_range><min>0</min><max>232</max></id_range></domains>\n'
      printf '%s\n' "$rules"
      printf '      </allow_rule>\n'
    fi
    cat <<EOF
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  } >"$outdir/permissions-$role.xml"
  sign "$outdir/permissions-$role.xml" "$outdir/permissions-$role.p7s"
}

# --- Fast DDS profiles -----------------------------------------------------------------------------
security_properties() {  # role
  local role="$1" p
  for p in \
    "dds.sec.auth.plugin|builtin.PKI-DH" \
    "dds.sec.auth.builtin.PKI-DH.identity_ca|file://$outdir/ca.pem" \
    "dds.sec.auth.builtin.PKI-DH.identity_certificate|file://$outdir/$role.pem" \
    "dds.sec.auth.builtin.PKI-DH.private_key|file://$outdir/$role.key" \
    "dds.sec.access.plugin|builtin.Access-Permissions" \
    "dds.sec.access.builtin.Access-Permissions.permissions_ca|file://$outdir/ca.pem" \
    "dds.sec.access.builtin.Access-Permissions.governance|file://$outdir/governance.p7s" \
    "dds.sec.access.builtin.Access-Permissions.permissions|file://$outdir/permissions-$role.p7s" \
    "dds.sec.crypto.plugin|builtin.AES-GCM-GMAC"; do
    printf '            <property><name>%s</name><value>%s</value></property>\n' "${p%%|*}" "${p#*|}"
  done
}

# UDP (--transport udp): as deploy/profiles/multihost.xml, but with larger messages than 1472 bytes: the
# authentication handshake carries the identity certificate and the signed permissions (~4 KB) in one
# message that the builtin stateless writer cannot fragment, and with 1472 bytes Fast DDS fails it
# ("Cannot serialize ParticipantGenericMessage") and no participant ever authenticates. Measured in network
# namespaces: 4,432 bytes (3 IP fragments on a 1500-byte MTU link) never authenticates, 5,912 (4 fragments)
# does. Every datagram of that size is that many IP fragments, and one lost frame loses the datagram: a
# lossy link costs more repairs than without security (16 KiB, the default: 12 fragments).
# TCP (the default): see below.
transport_xml() {  # role
  if [ "$transport" = tcp ]; then
    # TCP: the learner is the TCP server, every other participant a client of it. A message goes as one
    # stream write, so neither the handshake nor the data needs IP fragmentation, and a lost frame costs
    # the retransmission of one segment.
    local listen=""
    [ "$1" = learner ] && listen="<listening_ports><port>$tcp_port</port></listening_ports>"
    cat <<EOF
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>rqf.secure.tcp</transport_id>
        <type>TCPv4</type>
        $listen
        <enable_tcp_nodelay>true</enable_tcp_nodelay>
        <keep_alive_frequency_ms>2000</keep_alive_frequency_ms>
        <keep_alive_timeout_ms>10000</keep_alive_timeout_ms>
        <sendBufferSize>16777216</sendBufferSize>
        <receiveBufferSize>16777216</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
EOF
    return
  fi
  cat <<EOF
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>rqf.secure.udp</transport_id>
        <type>UDPv4</type>
        <maxMessageSize>$max_message_size</maxMessageSize>
        <sendBufferSize>16777216</sendBufferSize>
        <receiveBufferSize>16777216</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
EOF
}

initial_peers_xml() {  # role
  if [ "$transport" = tcp ]; then
    # The TCP clients connect to the learner's listening port; the learner (the server) needs no peer.
    [ "$1" = learner ] && return
    cat <<EOF
          <!-- The learner's TCP port: every process connects there and discovery runs over that connection. -->
          <initialPeersList>
            <locator><tcpv4><address>$learner_host</address><physical_port>$tcp_port</physical_port></tcpv4></locator>
          </initialPeersList>
EOF
    return
  fi
  cat <<EOF
          <!-- The learner's host: every process announces itself there by unicast (the well-known
               discovery ports of the domain); the learner answers at the address each one announces. -->
          <initialPeersList>
            <locator><udpv4><address>$learner_host</address></udpv4></locator>
          </initialPeersList>
EOF
}

make_client_profile() {  # role
  local role="$1"
  cat >"$outdir/$role.xml" <<EOF
<?xml version="1.0" encoding="UTF-8" ?>
<!-- rqf secure profile of role '$role' (made by deploy/security/make-pki.sh): ${transport^^} only, simple
     discovery with the learner's host $learner_host as initial peer, DDS-Security with the files of
     $outdir. Use: --dds-profile $outdir/$role.xml, WITHOUT --discovery-server. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
$(transport_xml "$role")
    <participant profile_name="rqf.$role">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports><transport_id>rqf.secure.$transport</transport_id></userTransports>
        <sendSocketBufferSize>16777216</sendSocketBufferSize>
        <listenSocketBufferSize>16777216</listenSocketBufferSize>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SIMPLE</discoveryProtocol>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
          </discovery_config>
$(initial_peers_xml "$role")
        </builtin>
        <propertiesPolicy>
          <properties>
$(security_properties "$role")
          </properties>
        </propertiesPolicy>
      </rtps>
    </participant>
  </profiles>
</dds>
EOF
  chmod 0644 "$outdir/$role.xml"
}


for role in learner actor recorder operator "${deny_roles[@]}"; do make_identity "$role"; done

make_permissions learner "*params *control *status *command_reply" "*transitions *episodes *status *command *control"
make_permissions actor "*transitions *episodes *status" "*params *control"
make_permissions recorder "" "*transitions *episodes *params *control *status *command"
# Only the operator's identity may command the learner; an actor's cannot (tests/integration/security_test.cc).
make_permissions operator "*command" "*command_reply *control"
for name in "${deny_roles[@]}"; do make_permissions "$name" "" ""; done
for role in learner actor recorder operator "${deny_roles[@]}"; do make_client_profile "$role"; done

# Every identity must verify against the CA, every document against its signature.
for role in learner actor recorder operator "${deny_roles[@]}"; do
  openssl verify -CAfile "$outdir/ca.pem" "$outdir/$role.pem" >/dev/null
  openssl smime -verify -in "$outdir/permissions-$role.p7s" -CAfile "$outdir/ca.pem" -out /dev/null 2>/dev/null
done
openssl smime -verify -in "$outdir/governance.p7s" -CAfile "$outdir/ca.pem" -out /dev/null 2>/dev/null
echo "make-pki: wrote CA, identities (learner actor recorder operator ${deny_roles[*]}), signed governance and permissions, and profiles to $outdir"
