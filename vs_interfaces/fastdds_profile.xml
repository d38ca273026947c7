<?xml version="1.0" encoding="UTF-8"?>
<!-- vs-suite Fast DDS profile: a shared-memory segment large enough for whole 640x480 rgb8 images
     (the default ~0.5 MB segment fragments them and best-effort readers then lose frames), plus UDPv4 on
     the loopback interface for discovery: nothing outside this host can reach the graph. Selected by vs_interfaces.runtime.prepare_environment(). -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>vs_shm</transport_id>
      <type>SHM</type>
      <segment_size>16777216</segment_size>
      <maxMessageSize>4194304</maxMessageSize>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>vs_udp</transport_id>
      <type>UDPv4</type>
      <!-- this host only: the participant listens on the loopback interface, so no other host can reach the
           graph even when it knows the address (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST alone only stops
           announcing: a peer that lists this host in its ROS_STATIC_PEERS is still answered; measured,
           tests/graph/test_reliability_reach.py). Nodes on several hosts use VS_FASTDDS_PROFILE=udp. -->
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="vs_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>vs_shm</transport_id>
        <transport_id>vs_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
