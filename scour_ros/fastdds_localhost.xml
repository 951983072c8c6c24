<?xml version="1.0" encoding="UTF-8"?>
<!-- scourwatch default: DDS on this host only. Shared memory, plus UDP bound to the loopback
     interface alone (discovery multicast joined on lo only). Applied by msgs_schema.runtime.
     localhost_defaults unless the user chose their own profile or discovery range. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>scourwatch_shm</transport_id>
      <type>SHM</type>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>scourwatch_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="scourwatch_localhost" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>scourwatch_shm</transport_id>
        <transport_id>scourwatch_loopback</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
