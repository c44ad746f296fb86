#pragma once
// The figures of a run directory, drawn by deploy/plots/kairos_plots.py
// (python3-matplotlib). The interpreter is $KAIROS_PYTHON, else
// /usr/bin/python3 (Debian's, where python3-matplotlib installs), else python3.
#include <string>

namespace kairos::sim {

struct PlotResult {
  bool ok = false;
  std::string message;  ///< what went wrong, or where the figures are
};

/// `mode` is "run" (one run directory) or "sweep" (a directory of runs).
PlotResult draw_plots(const std::string& mode, const std::string& directory);

}  // namespace kairos::sim
