# libFuzzer targets (clang only): cmake -DCMAKE_CXX_COMPILER=clang++ -DKAIROS_FUZZ=ON.
# deploy/fuzz.sh builds and runs them; see docs/faults.md.
foreach(t scenario messages)
  add_executable(kairos_fuzz_${t} fuzz_${t}.cpp)
  target_link_options(kairos_fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(kairos_fuzz_${t} PRIVATE KAIROS_SOURCE_DIR="${KAIROS_SOURCE_DIR}")
endforeach()
target_link_libraries(kairos_fuzz_scenario PRIVATE kairos_common kairos_warnings)
target_link_libraries(kairos_fuzz_messages PRIVATE kairos_bus kairos_warnings)
# Both at once: `--target a b` builds them one after the other with the
# Makefile generator, which left a core idle behind scenario.cpp.
add_custom_target(kairos_fuzzers)
add_dependencies(kairos_fuzzers kairos_fuzz_scenario kairos_fuzz_messages)
