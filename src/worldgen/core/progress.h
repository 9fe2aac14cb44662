// Progress and cancel hooks for long work (OpenVDB's interrupter, as a plain struct).
#pragma once

#include <functional>
#include <string_view>

namespace wg {

/// @brief Hooks a long operation calls; both optional, both may be called from any thread.
struct Progress {
  /// fraction in [0, 1] of the current stage, and the stage's name ("bake valley").
  std::function<void(std::string_view stage, double fraction)> report;
  /// returns true when the caller wants the work to stop (it then throws wg::Cancelled).
  std::function<bool()> cancelled;

  void operator()(std::string_view stage, double fraction) const {
    if (report) report(stage, fraction);
  }
  bool should_stop() const { return cancelled && cancelled(); }
};

}  // namespace wg
