<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS participant defaults for every il process (FASTRTPS_DEFAULT_PROFILES_FILE; ./run and `il` set
     it unless it is already set). A participant announces itself every 0.25 s instead of every 3 s, so a
     node that starts late or is restarted is matched within a fraction of a second (measured here: at most
     0.22 s against up to 2.3 s with the defaults); a dead one is dropped after 10 s instead of 20. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="il_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>0</sec><nanosec>250000000</nanosec></leaseAnnouncement>
            <initialAnnouncements><count>10</count><period><nanosec>50000000</nanosec></period></initialAnnouncements>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
