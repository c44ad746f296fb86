# Operator tools: kairos-launch (starts and watches a distributed run) and
# kairos-echo (prints any topic of a running system, or its discovery graph).
# kairos_launch: the launcher in parts (launch/*.hpp), each testable without
# starting DDS or processes (tests/test_launcher.cpp).
add_library(kairos_launch
  launch/options.cpp
  launch/preflight.cpp
  launch/supervisor.cpp
  launch/schedule.cpp
  launch/clock_observer.cpp
  launch/report.cpp
  launch/run.cpp
  netns.cpp
  emit.cpp)
target_include_directories(kairos_launch PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(kairos_launch PUBLIC kairos_dds kairos_plots kairos_common CLI11::CLI11 PRIVATE kairos_warnings kairos_cold_code)

add_executable(kairos-launch kairos_launch_main.cpp)
target_link_libraries(kairos-launch PRIVATE kairos_launch kairos_warnings kairos_cold_code)

add_executable(kairos-echo kairos_echo_main.cpp)
target_link_libraries(kairos-echo PRIVATE kairos_dds kairos_warnings kairos_cold_code)

# kairos-intruder: security experiments, an outsider trying to read and forge.
add_executable(kairos-intruder kairos_intruder_main.cpp intruder.cpp)
target_link_libraries(kairos-intruder PRIVATE kairos_dds kairos_warnings kairos_cold_code)

# Bus recordings: kairos-record writes one SQLite file (recording.hpp, no DDS
# in it), kairos-echo --from reads it, kairos-replay republishes it.
find_package(SQLite3 REQUIRED)
add_library(kairos_recording recording.cpp sample_json.cpp)
target_include_directories(kairos_recording PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(kairos_recording PUBLIC SQLite::SQLite3 kairos_idl nlohmann_json::nlohmann_json PRIVATE kairos_warnings kairos_transport_code)
target_link_libraries(kairos-echo PRIVATE kairos_recording)
add_library(kairos_topic_selection topic_selection.cpp)
target_include_directories(kairos_topic_selection PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(kairos_topic_selection PUBLIC kairos_dds PRIVATE kairos_warnings kairos_transport_code)
add_executable(kairos-record kairos_record_main.cpp recorder.cpp)
target_link_libraries(kairos-record PRIVATE kairos_dds kairos_recording kairos_topic_selection kairos_warnings kairos_transport_code)
# kairos-launch --record starts kairos-record and reports what its file holds.
target_link_libraries(kairos_launch PUBLIC kairos_recording kairos_topic_selection)
add_executable(kairos-replay kairos_replay_main.cpp)
set_source_files_properties(kairos_replay_main.cpp kairos_record_main.cpp PROPERTIES COMPILE_OPTIONS "${KAIROS_COLD_OPTIONS}")  # command lines
target_link_libraries(kairos-replay PRIVATE kairos_dds kairos_recording kairos_warnings kairos_transport_code)
