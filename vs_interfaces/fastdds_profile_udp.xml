<?xml version="1.0" encoding="UTF-8"?>
<!-- vs-suite Fast DDS profile without shared memory: UDPv4 only, for nodes on different hosts or network
     namespaces (select with VS_FASTDDS_PROFILE=udp). TRUSTED NETWORKS ONLY: the Fast DDS of the PyPI wheels
     has no DDS-Security, so anyone on the segment and the domain can read and publish every topic.

     Images over UDP (docs/RELIABILITY.md, "Across hosts"): a 320x240 rgb8 image is 230 KB, sent as four
     64 KB RTPS fragments, each split by IP into ~45 packets on a 1500-byte MTU; a pair of images arrives
     in a burst of ~460 KB. With the kernel's default 208 KB socket buffers the receiver dropped parts of
     most bursts, and the reliable writer's default heartbeat period (3 s) repaired a lost fragment only
     seconds later: 105 of 600 lockstep frames missed their command. Hence:
     * 4 MB socket buffers (the kernel caps them at net.core.rmem_max / wmem_max: set both to >= 4194304,
       see docs/RELIABILITY.md);
     * reliable writers announce every 50 ms (heartbeatPeriod), readers answer at once (NACK after
       heartbeatResponseDelay 5 ms): a lost fragment is re-sent within tens of milliseconds. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>vs_udp</transport_id>
      <type>UDPv4</type>
      <maxMessageSize>65000</maxMessageSize>
      <sendBufferSize>4194304</sendBufferSize>
      <receiveBufferSize>4194304</receiveBufferSize>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="vs_participant_udp" is_default_profile="true">
    <rtps>
      <sendSocketBufferSize>4194304</sendSocketBufferSize>
      <listenSocketBufferSize>4194304</listenSocketBufferSize>
      <userTransports>
        <transport_id>vs_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
  <data_writer profile_name="vs_writer_udp" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>50000000</nanosec>
      </heartbeatPeriod>
      <nackResponseDelay>
        <sec>0</sec>
        <nanosec>0</nanosec>
      </nackResponseDelay>
    </times>
  </data_writer>
  <data_reader profile_name="vs_reader_udp" is_default_profile="true">
    <times>
      <heartbeatResponseDelay>
        <sec>0</sec>
        <nanosec>5000000</nanosec>
      </heartbeatResponseDelay>
    </times>
  </data_reader>
</profiles>
