<?xml version="1.0" encoding="UTF-8"?>
<!-- Several hosts: plain UDPv4, no shared memory (SHM would bypass the network between
     processes that share a machine, e.g. the namespaces of make test-net). Use with
     ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET (or ROS_STATIC_PEERS) and FASTRTPS_DEFAULT_PROFILES_FILE. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>scourwatch_udp</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="scourwatch_udp" is_default_profile="true">
    <rtps>
      <userTransports><transport_id>scourwatch_udp</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
  <!-- On a lossy link a lost sample is repaired at the writer's next heartbeat, and a reliable
       reader delivers nothing newer until then: Fast DDS's default period (3 s) stalls the
       streams for seconds at 5 % loss; 0.1 s keeps them flowing. -->
  <data_writer profile_name="scourwatch_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
