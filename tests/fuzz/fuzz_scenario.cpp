// libFuzzer target: the scenario loader on arbitrary text. Anything may be
// rejected (ScenarioError); nothing may crash, hang, leak or read out of
// bounds (built with AddressSanitizer and UBSan).
#include <cstddef>
#include <cstdint>
#include <string>

#include "kairos/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const kairos::Scenario s = kairos::load_scenario_text(text, "fuzz.yaml");
    (void)s.followers_count();
  } catch (const kairos::ScenarioError&) {
  }
  return 0;
}
