<?xml version="1.0" encoding="UTF-8"?>
<!-- vs-suite Fast DDS profile without shared memory: UDPv4 only, for nodes on different hosts or network
     namespaces (select with VS_FASTDDS_PROFILE=udp). -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>vs_udp</transport_id>
      <type>UDPv4</type>
      <maxMessageSize>65000</maxMessageSize>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="vs_participant_udp" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>vs_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
