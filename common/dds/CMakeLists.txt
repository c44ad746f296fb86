# kairos_dds: the thin transport adapter. Fast DDS participants, readers and
# writers built from the XML profiles in deploy/dds/, the topic names, the
# per-topic QoS, conversions between bus messages and the core's types, and
# message validation. The numerics never include anything from here.
add_library(kairos_dds
  src/participant.cpp
  src/topics.cpp
  src/messages.cpp
  src/process.cpp
  src/discovery.cpp
  src/clock_follower.cpp
)
target_include_directories(kairos_dds PUBLIC include)
target_link_libraries(kairos_dds PUBLIC kairos_idl kairos_agent_core kairos_common CLI11::CLI11 PRIVATE kairos_warnings)
target_compile_definitions(kairos_dds PRIVATE KAIROS_SOURCE_DIR="${KAIROS_SOURCE_DIR}")
