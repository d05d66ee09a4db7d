<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS participant defaults for every il process (FASTRTPS_DEFAULT_PROFILES_FILE; ./run and `il` set
     it unless it is already set).

     Discovery on one host. Under ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST there is no multicast: a
     participant announces itself to 127.0.0.1 at the ports of participant ids 0, 1, ... up to the UDP
     transport's maxInitialPeersRange, and rmw_fastrtps (Jazzy) sets that range to 32. An 11 v 11 match has 48
     participants (47 nodes and il match), and two participants whose ids are both 32 or more never learn of
     each other: the last-started players' skill and individual nodes were never linked (measured: of 40
     participants, each of ids 32-39 saw 33 nodes, all but the other seven). The UDPv4 transport below comes
     first in the participant's transports, so it is the one that expands the initial peers: 64 ids, room for
     a full match plus the ros2 CLI's own processes. rmw still adds its own UDPv4 transport (and the shared
     memory one that carries the data) after it, so discovery datagrams go out twice. Listing ids 32-63 port
     by port as initial peers instead sends each once, but the ports depend on ROS_DOMAIN_ID (a file per
     domain); measured at 11 v 11 against it, the spread between runs was as large as the difference
     (bench/README.md). Outside LOCALHOST discovery uses multicast, the range does not matter, and this
     transport is the only one (UDP, no shared memory).

     Announcements. A new participant announces itself ten times in its first half second, and every
     participant every 1 s instead of every 3 s, so a node that starts late or is restarted is matched within
     about a second (a restarted skill node plays again 9-13 cycles after it is up, against 12-21 with 3 s); a
     dead one is dropped after 10 s instead of 20. Announcing every 0.25 s matched a little sooner (6-10
     cycles) but cost an 11 v 11 match about a fifth of its speed.

     Repairs. A reliable writer sends a heartbeat every 0.25 s instead of every 3 s. A reader that is stalled
     (SIGSTOP, a loaded machine) while a writer sends a lot (~1 MB in a second here; ~0.1 MB lost nothing)
     loses some samples, and the reliable reader holds back every later sample until the lost one is repaired.
     Each new sample carries a heartbeat, so a writer that keeps sending repairs at once; but in sync mode the
     writers soon wait for the stalled node and send nothing, and the repair waits for the periodic heartbeat.
     Measured (tests/test_dds_repair.py, 20 percept-sized topics, 1 s at 30 Hz while the reader is stopped):
     with 3 s the burst's last sample came 0.9-1.9 s after the reader resumed, or not within 1.5 s, in most
     stalls; with 0.25 s, 0.05-0.27 s in each, also beside a running match. In the same-seed stall test a
     captain stalled for 1.2 s had its players' 4 s waits run out in 2 of 10 runs with 3 s, 0 of 10 with
     0.25 s. A writer sends a periodic heartbeat only while a reader has not acknowledged a sample (Fast DDS's
     StatefulWriter::send_periodic_heartbeat). Cost (bench/README.md, "The writers' heartbeat period"): sync
     mode as fast; in real time about 2% more CPU, and more runs with one cycle in which nearly every player's
     command is late. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>il_udpv4</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>64</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="il_participant" is_default_profile="true">
      <rtps>
        <userTransports><transport_id>il_udpv4</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <initialAnnouncements><count>10</count><period><nanosec>50000000</nanosec></period></initialAnnouncements>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <data_writer profile_name="il_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>250000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
