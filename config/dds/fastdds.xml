<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS defaults for every process of the project (runtime.dds_defaults points
  FASTRTPS_DEFAULT_PROFILES_FILE here unless the user set it).

  Why: a process killed with SIGKILL stays in its peers' discovery data, its
  readers still matched, until its lease runs out: 20 s by default (measured
  here: 20.1 s). The simulator's wait_for_subscribers would count such a ghost
  as the recorder or listener it waits for. With a 5 s lease announced every
  second, a ghost is gone within 5 s (measured: 3.0 s with a 3 s lease), while a
  live but busy participant has five announcements to get one through.
  Writers send a heartbeat every 5 ms (Fast DDS: 3 s) while a reader has not acknowledged
  what they wrote. A reader acknowledges only when a heartbeat asks, and in lockstep the
  simulator waits for the acknowledgements of readers outside its process every few hundred
  steps (quad_msgs_bridge/readers.py): measured, each such wait took the whole 3 s with the
  default, 5-9 ms with this. A writer whose readers have acknowledged sends none.
  Discovery range (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) is applied by the
  rmw on top of this profile: measured, nothing left loopback with it loaded.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="quadsim_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>5</sec></leaseDuration>
            <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <data_writer profile_name="quadsim_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>5000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
