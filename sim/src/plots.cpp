#include "kairos/sim/plots.hpp"

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>

namespace kairos::sim {
namespace {
std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}
}  // namespace

PlotResult draw_plots(const std::string& mode, const std::string& directory) {
  namespace fs = std::filesystem;
  std::string script = KAIROS_SOURCE_DIR "/deploy/plots/kairos_plots.py";
  if (const char* env = std::getenv("KAIROS_PLOTS")) script = env;
  if (!fs::exists(script)) return {false, "plot script not found at " + script + " (set KAIROS_PLOTS)"};
  std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  if (const char* env = std::getenv("KAIROS_PYTHON")) python = env;
  const std::string log = (fs::path(directory) / "plots.log").string();
  const std::string cmd = quote(python) + " " + quote(script) + " " + mode + " " + quote(directory) + " > " +
                          quote(log) + " 2>&1";
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    const int code = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
    return {false, "plotting failed (exit " + std::to_string(code) + "), see " + log};
  }
  return {true, "figures in " + directory};
}

}  // namespace kairos::sim
