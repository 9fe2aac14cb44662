// The render's own memory counted before it is allocated: caches, majorants and the film
// each charge a MemoryBudget first, which refuses (BudgetError, exit 2) above the scene's
// `world.memory_budget_mib` with a message naming what asked and how much is left.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include <fmt/format.h>

#include <worldgen/core/error.h>

namespace wg::render {

class MemoryBudget {
 public:
  /// @brief `limit` bytes (0 = unlimited) of which `used` are taken; `label` names the
  /// setting in messages ("scene.toml: world.memory_budget_mib (4096 MiB)").
  MemoryBudget(uint64_t limit, uint64_t used, std::string label) : m_limit(limit), m_used(used), m_label(std::move(label)) {}
  /// @brief Takes `bytes` for `what`, or throws BudgetError.
  void charge(uint64_t bytes, std::string_view what) {
    if (m_limit > 0 && m_used + bytes > m_limit)
      throw BudgetError(fmt::format("{}: {} would need {:.1f} MiB, above the {:.1f} MiB left of it", m_label.empty() ? "memory budget" : m_label,
                                    what, double(bytes) / 1048576.0, double(m_limit - std::min(m_limit, m_used)) / 1048576.0));
    m_used += bytes;
  }
  uint64_t used() const { return m_used; }
  uint64_t limit() const { return m_limit; }

 private:
  uint64_t m_limit, m_used;
  std::string m_label;
};

}  // namespace wg::render
