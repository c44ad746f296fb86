# libFuzzer targets (clang only): cmake -DCMAKE_CXX_COMPILER=clang++ -DKAIROS_FUZZ=ON.
# deploy/fuzz.sh builds and runs them; see docs/faults.md.
foreach(t scenario messages)
  add_executable(kairos_fuzz_${t} fuzz_${t}.cpp)
  target_link_options(kairos_fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(kairos_fuzz_${t} PRIVATE KAIROS_SOURCE_DIR="${KAIROS_SOURCE_DIR}")
endforeach()
target_link_libraries(kairos_fuzz_scenario PRIVATE kairos_common kairos_warnings)
target_link_libraries(kairos_fuzz_messages PRIVATE kairos_bus kairos_warnings)
