// Validating access to one TOML table: typed getters with ranges, key paths in every
// message ("scene.toml: volume[2].fbm.octaves: must be an integer in [1, 16], got 40"), and
// finish() reporting every key nobody asked for (pbrt's ReportUnused). Header-only use of
// toml++ stays inside scene/.
#pragma once

#include <array>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <toml++/toml.h>

#include <worldgen/core/error.h>
#include <worldgen/core/math.h>

namespace wg::scene {

class TomlReader {
 public:
  TomlReader(const toml::table* table, std::string path, std::string file);

  const std::string& path() const { return m_path; }
  const std::string& file() const { return m_file; }
  bool present() const { return m_table != nullptr; }
  bool has(std::string_view key) const;
  /// @brief Whether `key` is present and holds a string.
  bool is_string(std::string_view key) const { return m_table && m_table->get(key) && m_table->get(key)->is_string(); }
  /// @brief The key path of `key` inside this table ("volume[2].fbm" + ".octaves").
  std::string key_path(std::string_view key) const;
  [[noreturn]] void fail(std::string_view key, const std::string& message) const;
  /// @brief Fails unless `key` is present; a misspelling of it in the table is named instead.
  void require(std::string_view key, std::string_view what) const;

  double number(std::string_view key, double def, double lo, double hi, std::string_view unit = {});
  std::optional<double> opt_number(std::string_view key, double lo, double hi, std::string_view unit = {});
  /// @brief A number in the open interval (lo, hi).
  double number_open(std::string_view key, double def, double lo, double hi, std::string_view unit = {});
  /// @brief A number in (0, hi].
  double number_positive(std::string_view key, double def, double hi, std::string_view unit = {});
  int64_t integer(std::string_view key, int64_t def, int64_t lo, int64_t hi);
  bool boolean(std::string_view key, bool def);
  std::string string(std::string_view key, std::string def, const std::vector<std::string>& allowed = {});
  std::optional<std::string> opt_string(std::string_view key);
  std::string required_string(std::string_view key);
  Vec3d vec3(std::string_view key, Vec3d def, double lo = -1e30, double hi = 1e30);
  std::optional<Vec3d> opt_vec3(std::string_view key, double lo = -1e30, double hi = 1e30);
  Vec3d required_vec3(std::string_view key);
  /// @brief One number for every RGB channel, or an array of three, each in [lo, hi].
  Vec3d rgb(std::string_view key, Vec3d def, double lo, double hi, std::string_view unit = {});
  /// @brief A [lo, hi] pair with lo ≤ hi, each in [min, max].
  std::pair<double, double> range(std::string_view key, std::pair<double, double> def, double min, double max);
  std::vector<double> numbers(std::string_view key, double lo, double hi);
  std::vector<std::string> strings(std::string_view key, std::vector<std::string> def, const std::vector<std::string>& allowed);

  /// @brief A calendar date: a TOML local date (2026-06-21) or a string "YYYY-MM-DD";
  /// absent → nullopt. Returns {year, month, day}, validated (month 1–12, day in the month).
  std::optional<std::array<int, 3>> opt_date(std::string_view key);
  /// @brief A clock time: a TOML local time (18:30:00) or a string "HH:MM" / "HH:MM:SS";
  /// absent → nullopt. Returns hours (0 ≤ h < 24, fractional).
  std::optional<double> opt_clock_time(std::string_view key);
  /// @brief A sub-table (absent → a reader with no table: every getter returns its default).
  TomlReader table(std::string_view key);
  /// @brief An array of tables `[[key]]` (or `key = [{...}]`); absent → empty.
  std::vector<TomlReader> tables(std::string_view key);

  /// @brief Throws for the first key of this table that no getter read.
  void finish() const;

 private:
  const toml::node* get(std::string_view key);
  [[noreturn]] void type_error(std::string_view key, const toml::node& n, std::string_view expected) const;
  double as_number(std::string_view key, const toml::node& n) const;

  const toml::table* m_table;
  std::string m_path, m_file;
  std::set<std::string, std::less<>> m_used;
};

/// @brief "a string", "an integer" … for messages.
std::string_view toml_type_name(const toml::node& n);

}  // namespace wg::scene
