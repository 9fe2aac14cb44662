#include "progress_bar.h"

#include <cstdio>

#include <fmt/format.h>
#include <unistd.h>

namespace wg::cli {

ProgressBar::ProgressBar() : m_tty(::isatty(STDERR_FILENO) != 0) {}

void ProgressBar::update(std::string_view stage, double fraction) {
  std::lock_guard lock(m_mutex);
  if (stage != m_stage) {
    if (m_open) std::fputc('\n', stderr);
    m_open = false;
    m_stage = std::string(stage);
    m_last_quarter = -1;
    m_last_percent = -1;
  }
  const int percent = int(fraction * 100.0 + 1e-9);
  if (m_tty) {
    const auto now = std::chrono::steady_clock::now();
    if (percent == m_last_percent || (percent < 100 && now - m_last_draw < std::chrono::milliseconds(100))) return;
    m_last_draw = now;
    m_last_percent = percent;
    constexpr int kWidth = 30;
    const int filled = percent * kWidth / 100;
    fmt::print(stderr, "\r{:<24} [{}{}] {:3d}%", m_stage, std::string(size_t(filled), '#'), std::string(size_t(kWidth - filled), ' '), percent);
    std::fflush(stderr);
    m_open = true;
  } else {
    const int quarter = percent / 25;
    if (quarter == m_last_quarter) return;
    m_last_quarter = quarter;
    fmt::print(stderr, "{} {}%\n", m_stage, quarter * 25);
  }
}

void ProgressBar::finish_line() {
  std::lock_guard lock(m_mutex);
  if (m_open) std::fputc('\n', stderr);
  m_open = false;
  // a terminal's bar is drawn again below the lines printed between its updates; a log's
  // quarters are not said twice
  if (m_tty) m_stage.clear();
}

}  // namespace wg::cli
