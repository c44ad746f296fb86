# A second DDS implementation: kairos-cyclone-peer, a plain C program against
# Cyclone DDS (Debian cyclonedds-dev, cyclonedds-tools) whose types Cyclone's
# idlc generates from the project's IDL at build time. It shares no code with
# Kairos; it.interop drives a lockstep run with it (tests/integration/test_interop.py).
find_package(CycloneDDS 0.10 QUIET CONFIG)
if(NOT CycloneDDS_FOUND)
  message(STATUS "Cyclone DDS not found (Debian: cyclonedds-dev cyclonedds-tools): kairos-cyclone-peer and it.interop are not built")
  return()
endif()
enable_language(C)
# Every type is @final in the IDL, as fastddsgen 2.9 serializes them.
idlc_generate(TARGET kairos_cyclone_types FILES ${KAIROS_SOURCE_DIR}/idl/kairos.idl)
add_executable(kairos-cyclone-peer cyclone_peer.c)
set_target_properties(kairos-cyclone-peer PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS ON)
target_link_libraries(kairos-cyclone-peer PRIVATE kairos_cyclone_types CycloneDDS::ddsc m kairos_warnings)
set(KAIROS_CYCLONE_PEER $<TARGET_FILE:kairos-cyclone-peer> PARENT_SCOPE)
