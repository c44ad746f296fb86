# kairos_idl: the bus types, generated at build time by fastddsgen from
# kairos.idl (generated code is built, never edited).
#
# The types' TypeObjects (fastddsgen -typeobject) come from a second run into
# a directory of their own, and only kairosTypeObject.{h,cxx} are taken from
# it: with -typeobject, fastddsgen 2.9 also makes every message constructor
# call registerkairosTypes(), 18 heap allocations each time a message or a
# stamp is made (caught by Allocations.AFaultFreeLinkStepAllocatesNothing).
# Kairos registers them once per process instead (common/dds/src/type_objects.cpp),
# and every endpoint then announces its type's TypeObject (docs/interop.md).
find_program(FASTDDSGEN fastddsgen REQUIRED)
set(KAIROS_IDL_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(KAIROS_IDL_TYPEOBJECT_RUN ${CMAKE_CURRENT_BINARY_DIR}/generated-typeobject)
# The generated TypeObject code does not compile with clang 14 (Fast DDS
# 2.9's dynamic-types headers make fastcdr's own comparisons ambiguous), so
# the clang builds (the fuzzers) go without: their processes announce type
# names only.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set(KAIROS_TYPE_OBJECTS_DEFAULT ON)
else()
  set(KAIROS_TYPE_OBJECTS_DEFAULT OFF)
endif()
option(KAIROS_TYPE_OBJECTS "Generate the types' TypeObjects and announce them in discovery" ${KAIROS_TYPE_OBJECTS_DEFAULT})
set(KAIROS_IDL_SOURCES
  ${KAIROS_IDL_OUT}/kairos.cxx
  ${KAIROS_IDL_OUT}/kairosPubSubTypes.cxx)
if(KAIROS_TYPE_OBJECTS)
  list(APPEND KAIROS_IDL_SOURCES ${KAIROS_IDL_OUT}/kairosTypeObject.cxx)
endif()
add_custom_command(
  OUTPUT ${KAIROS_IDL_OUT}/kairos.cxx ${KAIROS_IDL_OUT}/kairosPubSubTypes.cxx
         ${KAIROS_IDL_OUT}/kairos.h ${KAIROS_IDL_OUT}/kairosPubSubTypes.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${KAIROS_IDL_OUT}
  COMMAND ${FASTDDSGEN} -replace -d ${KAIROS_IDL_OUT} ${CMAKE_CURRENT_SOURCE_DIR}/kairos.idl
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/kairos.idl
  COMMENT "fastddsgen kairos.idl"
  VERBATIM)
add_custom_command(
  OUTPUT ${KAIROS_IDL_OUT}/kairosTypeObject.cxx ${KAIROS_IDL_OUT}/kairosTypeObject.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${KAIROS_IDL_TYPEOBJECT_RUN} ${KAIROS_IDL_OUT}
  COMMAND ${FASTDDSGEN} -replace -typeobject -d ${KAIROS_IDL_TYPEOBJECT_RUN} ${CMAKE_CURRENT_SOURCE_DIR}/kairos.idl
  COMMAND ${CMAKE_COMMAND} -E copy ${KAIROS_IDL_TYPEOBJECT_RUN}/kairosTypeObject.cxx ${KAIROS_IDL_TYPEOBJECT_RUN}/kairosTypeObject.h ${KAIROS_IDL_OUT}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/kairos.idl
  COMMENT "fastddsgen -typeobject kairos.idl (TypeObjects only)"
  VERBATIM)
add_library(kairos_idl STATIC ${KAIROS_IDL_SOURCES})
target_include_directories(kairos_idl SYSTEM PUBLIC ${KAIROS_IDL_OUT})
target_link_libraries(kairos_idl PUBLIC fastrtps fastcdr)
if(KAIROS_TYPE_OBJECTS)
  target_compile_definitions(kairos_idl PUBLIC KAIROS_TYPE_OBJECTS=1)
endif()
set_target_properties(kairos_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)
