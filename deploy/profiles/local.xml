<?xml version="1.0" encoding="UTF-8" ?>
<!--
  rqf "local" profile: every process of the run on this machine.

  Data goes through shared memory; UDPv4 on the loopback interface only is there for discovery
  fall-back and for tools that cannot use Fast DDS's shared memory (Cyclone DDS, a recorder in a
  container). Nothing leaves the host.

  Shared-memory segment: each participant's segment holds the samples it has sent and that readers
  have not yet consumed. Fast DDS's default of 512 KiB cannot hold one 2.2 MB Params sample (it logs
  "segment_size may be insufficient" and crawls at ~30 samples/s); 32 MiB holds the weights several
  times over plus a window of transition batches. Each process still logs that warning once, just after it
  joins (measured: with 32 MiB and with 128 MiB alike, never again in a 2,500-episode run, nothing lost); a
  larger segment does not remove it, and it is explained once in README ("Running").

  Selected with ParticipantOptions.profile = "local", RQF_DDS_PROFILE=local, or by default. Loaded by
  common/transport with load_XML_profiles_file(); the participant profile name must be
  "rqf.<file stem>".
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>rqf.local.shm</transport_id>
        <type>SHM</type>
        <segment_size>33554432</segment_size>
        <!-- Messages each reader port may have queued before a writer's send waits. -->
        <port_queue_capacity>1024</port_queue_capacity>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>rqf.local.udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="rqf.local">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>rqf.local.shm</transport_id>
          <transport_id>rqf.local.udp</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SIMPLE</discoveryProtocol>
            <!-- Announce every 1 s and forget a silent peer after 5 s (defaults 3 s / 20 s), so that a
                 killed process is noticed, and a restarted one found, within seconds. -->
            <initialAnnouncements>
              <count>5</count>
              <period><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <leaseDuration><sec>5</sec></leaseDuration>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
