# kairos_security: DDS-Security artifacts from a scenario's graph (grants,
# governance, permissions, the openssl CLI that signs them) and the checks a
# process runs on its files before Fast DDS loads them. No DDS in here.
find_package(OpenSSL REQUIRED)
add_library(kairos_security src/artifacts.cpp src/check.cpp)
set_source_files_properties(src/artifacts.cpp src/check.cpp PROPERTIES COMPILE_OPTIONS "${KAIROS_COLD_OPTIONS}")  # startup only
target_include_directories(kairos_security PUBLIC include)
target_link_libraries(kairos_security PUBLIC kairos_common PRIVATE OpenSSL::Crypto kairos_warnings)
