# kairos_idl: the bus types, generated at build time by fastddsgen from
# kairos.idl (generated code is built, never edited).
find_program(FASTDDSGEN fastddsgen REQUIRED)
set(KAIROS_IDL_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(KAIROS_IDL_SOURCES
  ${KAIROS_IDL_OUT}/kairos.cxx
  ${KAIROS_IDL_OUT}/kairosPubSubTypes.cxx)
add_custom_command(
  OUTPUT ${KAIROS_IDL_SOURCES} ${KAIROS_IDL_OUT}/kairos.h ${KAIROS_IDL_OUT}/kairosPubSubTypes.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${KAIROS_IDL_OUT}
  COMMAND ${FASTDDSGEN} -replace -d ${KAIROS_IDL_OUT} ${CMAKE_CURRENT_SOURCE_DIR}/kairos.idl
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/kairos.idl
  COMMENT "fastddsgen kairos.idl"
  VERBATIM)
add_library(kairos_idl STATIC ${KAIROS_IDL_SOURCES})
target_include_directories(kairos_idl SYSTEM PUBLIC ${KAIROS_IDL_OUT})
target_link_libraries(kairos_idl PUBLIC fastrtps fastcdr)
set_target_properties(kairos_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)
