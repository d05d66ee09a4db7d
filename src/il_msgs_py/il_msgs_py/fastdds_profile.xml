<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS participant defaults for every il process (FASTRTPS_DEFAULT_PROFILES_FILE; ./run and `il` set
     it unless it is already set). A new participant announces itself ten times in its first half second,
     and every participant every 1 s instead of every 3 s, so a node that starts late or is restarted is
     matched within about a second (a restarted skill node plays again 9-13 cycles after it is up, against
     12-21 with 3 s); a dead one is dropped after 10 s instead of 20. Announcing every 0.25 s matched a
     little sooner (6-10 cycles) but cost an 11 v 11 match (47 participants, each announcing to all the
     others) about a fifth of its speed. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="il_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <initialAnnouncements><count>10</count><period><nanosec>50000000</nanosec></period></initialAnnouncements>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
