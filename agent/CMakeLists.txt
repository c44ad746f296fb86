# kairos_agent_core: the follower's controller, equation by equation.
add_library(kairos_agent_core
  src/critic.cpp
  src/policy.cpp
  src/bellman.cpp
  src/replay_stack.cpp
  src/critic_update.cpp
  src/follower.cpp
  src/off_policy.cpp
  src/certification.cpp
  src/policy_iteration.cpp
  src/transient_plan.cpp
  src/checkpoint.cpp
  src/report.cpp
)
target_include_directories(kairos_agent_core PUBLIC include)
target_link_libraries(kairos_agent_core PUBLIC kairos_common PRIVATE kairos_warnings)

# The agent's side of the messages layer (command_message.hpp): kept out of
# kairos_agent_core, which has no IDL types in it.
add_library(kairos_agent_bus src/command_message.cpp)
target_link_libraries(kairos_agent_bus PUBLIC kairos_agent_core kairos_bus PRIVATE kairos_warnings)

add_executable(kairos-agent src/agent_main.cpp src/agent_process.cpp)
set_source_files_properties(src/agent_main.cpp PROPERTIES COMPILE_OPTIONS "${KAIROS_COLD_OPTIONS}")  # the command line
target_link_libraries(kairos-agent PRIVATE kairos_agent_bus kairos_dds kairos_warnings kairos_transport_code)
