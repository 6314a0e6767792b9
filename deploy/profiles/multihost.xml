<?xml version="1.0" encoding="UTF-8" ?>
<!--
  rqf "multihost" profile: the learner on one host, actors on others.

  UDPv4 only (no shared memory, so two network namespaces on one machine behave like two hosts).
  Discovery through a Fast DDS discovery server instead of multicast, which many networks drop:
      fastdds discovery -i 0 -l <server IP> -p 11811     (or deploy/run-discovery-server.sh)
  Every rqf process is its client. The address below is a placeholder for single-machine tests; a
  deployment sets ParticipantOptions.discovery_server or RQF_DISCOVERY_SERVER=IP:port (which
  replaces this list), so this file needs no edit per site.

  Sizes for the 2.2 MB Params sample:
    - maxMessageSize 1472 = a 1500-byte Ethernet MTU less IP and UDP headers. A Params sample then
      goes as ~1,600 RTPS fragments that each fit one frame, so a lost frame costs one fragment's
      repair. With 64 KB datagrams (Fast DDS's default) every datagram is ~45 IP fragments and one
      lost frame loses all of them: at 10 % loss almost no datagram would ever arrive whole.
      Measured with deploy/netns-rehearsal.sh (paper-sized 2.2 MB weights, 10 % frame loss each way on
      the actor links): with 1472 the smoke run completes, weights p50 ~270 ms at the actors; with
      16 KiB datagrams (~11 frames each) it had not finished after 350 s. Without loss 16 KiB is faster
      (weights p50 ~65 ms against ~180 ms): a site with a clean network may raise it.
    - socket buffers of 16 MiB hold several Params samples per reader. Linux caps them at
      net.core.rmem_max / wmem_max (212,992 bytes by default): the deployment raises those
      (deploy/systemd/rqf-*.service do, before starting).
  Tested by tests/integration/multihost_test.cc (three network namespaces, also with 10 % loss).

  Selected with ParticipantOptions.profile = "multihost" or RQF_DDS_PROFILE=multihost.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>rqf.multihost.udp</transport_id>
        <type>UDPv4</type>
        <maxMessageSize>1472</maxMessageSize>
        <sendBufferSize>16777216</sendBufferSize>
        <receiveBufferSize>16777216</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="rqf.multihost">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>rqf.multihost.udp</transport_id>
        </userTransports>
        <sendSocketBufferSize>16777216</sendSocketBufferSize>
        <listenSocketBufferSize>16777216</listenSocketBufferSize>
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <!-- The prefix of "fastdds discovery -i 0". -->
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator>
                    <udpv4>
                      <address>127.0.0.1</address>
                      <port>11811</port>
                    </udpv4>
                  </locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
