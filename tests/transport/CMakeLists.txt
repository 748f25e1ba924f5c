# SPDX-License-Identifier: Apache-2.0
# Tests of transport/: one binary per header, all over memq:// or fakes, never real multicast.
edgetrack_add_test(transport_lcmtypes_test SOURCES lcmtypes_test.cpp LIBS edgetrack_transport
                   LABEL transport)
edgetrack_add_test(transport_recording_bus_test SOURCES recording_bus_test.cpp
                   LIBS edgetrack_transport LABEL transport)
edgetrack_add_test(transport_lcm_bus_test SOURCES lcm_bus_test.cpp LIBS edgetrack_transport
                   LABEL transport)
edgetrack_add_test(transport_publisher_test SOURCES publisher_test.cpp $<TARGET_OBJECTS:edgetrack_alloc_counter>
                   LIBS edgetrack_transport LABEL transport)
edgetrack_add_test(transport_latency_stats_test SOURCES latency_stats_test.cpp
                   LIBS edgetrack_transport LABEL transport)
edgetrack_add_test(transport_decode_test SOURCES decode_test.cpp LIBS edgetrack_transport
                   LABEL transport)
edgetrack_add_test(transport_lcm_url_test SOURCES lcm_url_test.cpp LIBS edgetrack_transport
                   LABEL transport)
edgetrack_add_test(transport_udpm_receiver_test SOURCES udpm_receiver_test.cpp
                   LIBS edgetrack_transport LABEL transport)
edgetrack_add_test(transport_lcm_log_reader_test SOURCES lcm_log_reader_test.cpp
                   LIBS edgetrack_transport LABEL transport)
