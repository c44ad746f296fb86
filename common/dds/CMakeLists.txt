# kairos_bus: the bus messages (IDL types), their validation, the receiving
# end of a link under the fault model and the step protocol. No participant:
# kairos-sim links it so that it checks and faults samples exactly as the
# processes do, and the unit tests drive the step protocol with fakes.
add_library(kairos_bus src/messages.cpp src/step_protocol.cpp src/wait.cpp)
target_include_directories(kairos_bus PUBLIC include)
target_link_libraries(kairos_bus PUBLIC kairos_idl kairos_common PRIVATE kairos_warnings)

# kairos_dds: the thin transport adapter. Fast DDS participants, readers and
# writers built from the XML profiles in deploy/dds/, the topic names, the
# per-topic QoS, process options. The numerics never include anything from here.
add_library(kairos_dds
  src/participant.cpp
  src/topics.cpp
  src/process.cpp
  src/discovery.cpp
  src/clock_follower.cpp
  src/type_objects.cpp
  src/thread_id.cpp
  src/send_timeout.cpp
)
target_include_directories(kairos_dds PUBLIC include)
target_link_libraries(kairos_dds PUBLIC kairos_security kairos_bus kairos_idl kairos_common CLI11::CLI11 PRIVATE kairos_warnings kairos_transport_code)
target_compile_definitions(kairos_dds PRIVATE KAIROS_SOURCE_DIR="${KAIROS_SOURCE_DIR}")
# process_main: the command line, the scenario, signals; once per process (kairos_cold_code).
set_source_files_properties(src/process.cpp PROPERTIES COMPILE_OPTIONS "${KAIROS_COLD_OPTIONS}")
