<?xml version="1.0" encoding="UTF-8" ?>
<!-- Kairos participant profile "kairos" (transport "shm"): Fast DDS builtin transports (shared
     memory between processes of one host, UDPv4 otherwise), multicast
     discovery, a 3 s lease so that a killed peer is noticed quickly.
     Measured hazard (Fast DDS 2.9): a process SIGKILLed while it holds a
     shared-memory port mutex can make a peer abort with "Interprocess mutex
     timeout when locking" (boost::interprocess), so the default profile is
     UDP only; use this one for speed when nothing is killed. -->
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
