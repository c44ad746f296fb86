# Operator tools: kairos-launch (starts and watches a distributed run) and
# kairos-echo (prints any topic of a running system, or its discovery graph).
add_executable(kairos-launch kairos_launch_main.cpp netns.cpp emit.cpp)
target_link_libraries(kairos-launch PRIVATE kairos_dds kairos_plots kairos_common CLI11::CLI11 kairos_warnings)

add_executable(kairos-echo kairos_echo_main.cpp)
target_link_libraries(kairos-echo PRIVATE kairos_dds kairos_warnings)

# kairos-intruder: security experiments, an outsider trying to read and forge.
add_executable(kairos-intruder kairos_intruder_main.cpp)
target_link_libraries(kairos-intruder PRIVATE kairos_dds kairos_warnings)
