// A progress display on stderr: a redrawn bar on a terminal, a line per quarter otherwise
// (logs stay readable). Thread-safe: bake workers report from any thread.
#pragma once

#include <chrono>
#include <mutex>
#include <string>
#include <string_view>

namespace wg::cli {

class ProgressBar {
 public:
  ProgressBar();
  void update(std::string_view stage, double fraction);
  /// @brief Ends the current bar line (before printing anything else).
  void finish_line();

 private:
  std::mutex m_mutex;
  bool m_tty;
  std::string m_stage;
  int m_last_quarter = -1;
  int m_last_percent = -1;
  std::chrono::steady_clock::time_point m_last_draw{};
  bool m_open = false;
};

}  // namespace wg::cli
