<?xml version="1.0" encoding="UTF-8" ?>
<!-- Kairos participant profile "kairos", the default: UDPv4 only (no shared
     memory, no data sharing). On loopback it is as fast as shared memory for
     Kairos's small samples (lockstep 908 vs 910-935 steps/s, ping-pong RTT
     95 vs 85-120 us), and a SIGKILLed peer cannot take another process down
     through a shared-memory mutex (seen with shm.xml in a kill experiment).
     Also for runs across network namespaces, containers and hosts.
     maxInitialPeersRange lets many participants share one host. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>kairos_udp</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>64</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="kairos" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>kairos_udp</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <initialAnnouncements>
              <count>5</count>
              <period><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
