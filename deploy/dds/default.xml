<?xml version="1.0" encoding="UTF-8" ?>
<!-- Kairos participant profile "kairos": Fast DDS's builtin transports (shared
     memory between processes of one host, UDPv4 otherwise), multicast
     discovery, a 3 s lease so that a killed peer is noticed quickly. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="kairos" is_default_profile="true">
      <rtps>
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
