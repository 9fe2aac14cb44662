#include <worldgen/scene/toml_reader.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace wg::scene {

std::string_view toml_type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a float";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::array: return "an array";
    case toml::node_type::table: return "a table";
    default: return "a date/time";
  }
}

namespace {
std::string fmt_range(double lo, double hi, std::string_view unit) {
  return fmt::format("[{}, {}]{}{}", lo, hi, unit.empty() ? "" : " ", unit);
}
std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "\"" : ", \"") + x + "\"";
  return s;
}
size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t prev = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t cur = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, prev + (a[i - 1] != b[j - 1])});
      prev = cur;
    }
  }
  return row[b.size()];
}
}  // namespace

TomlReader::TomlReader(const toml::table* table, std::string path, std::string file)
    : m_table(table), m_path(std::move(path)), m_file(std::move(file)) {}

bool TomlReader::has(std::string_view key) const { return m_table && m_table->contains(key); }

std::string TomlReader::key_path(std::string_view key) const {
  return m_path.empty() ? std::string(key) : m_path + "." + std::string(key);
}

void TomlReader::fail(std::string_view key, const std::string& message) const {
  throw KeyError(m_file, key.empty() ? m_path : key_path(key), message);
}

void TomlReader::require(std::string_view key, std::string_view what) const {
  if (has(key)) return;
  if (m_table)
    for (const auto& [k, v] : *m_table) {
      (void)v;
      if (!m_used.contains(k.str()) && edit_distance(k.str(), key) <= 2)
        fail(k.str(), fmt::format("unknown key (did you mean \"{}\"?)", key));
    }
  fail(key, fmt::format("is required ({})", what));
}

const toml::node* TomlReader::get(std::string_view key) {
  if (!m_table) return nullptr;
  m_used.emplace(key);
  return m_table->get(key);
}

void TomlReader::type_error(std::string_view key, const toml::node& n, std::string_view expected) const {
  fail(key, fmt::format("must be {}, got {}", expected, toml_type_name(n)));
}

double TomlReader::as_number(std::string_view key, const toml::node& n) const {
  if (auto f = n.as_floating_point()) return f->get();
  if (auto i = n.as_integer()) return double(i->get());
  type_error(key, n, "a number");
}

double TomlReader::number(std::string_view key, double def, double lo, double hi, std::string_view unit) {
  return opt_number(key, lo, hi, unit).value_or(def);
}

std::optional<double> TomlReader::opt_number(std::string_view key, double lo, double hi, std::string_view unit) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  const double v = as_number(key, *n);
  if (!(v >= lo && v <= hi)) fail(key, fmt::format("must be in {}, got {}", fmt_range(lo, hi, unit), v));
  return v;
}

double TomlReader::number_open(std::string_view key, double def, double lo, double hi, std::string_view unit) {
  const toml::node* n = get(key);
  if (!n) return def;
  const double v = as_number(key, *n);
  if (!(v > lo && v < hi))
    fail(key, fmt::format("must be in ({}, {}){}{}, got {}", lo, hi, unit.empty() ? "" : " ", unit, v));
  return v;
}

double TomlReader::number_positive(std::string_view key, double def, double hi, std::string_view unit) {
  const toml::node* n = get(key);
  if (!n) return def;
  const double v = as_number(key, *n);
  if (!(v > 0.0 && v <= hi)) fail(key, fmt::format("must be in (0, {}]{}{}, got {}", hi, unit.empty() ? "" : " ", unit, v));
  return v;
}

int64_t TomlReader::integer(std::string_view key, int64_t def, int64_t lo, int64_t hi) {
  const toml::node* n = get(key);
  if (!n) return def;
  const auto* i = n->as_integer();
  if (!i) type_error(key, *n, fmt::format("an integer in [{}, {}]", lo, hi));
  const int64_t v = i->get();
  if (v < lo || v > hi) fail(key, fmt::format("must be an integer in [{}, {}], got {}", lo, hi, v));
  return v;
}

bool TomlReader::boolean(std::string_view key, bool def) {
  const toml::node* n = get(key);
  if (!n) return def;
  const auto* b = n->as_boolean();
  if (!b) type_error(key, *n, "true or false");
  return b->get();
}

std::optional<std::string> TomlReader::opt_string(std::string_view key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  const auto* s = n->as_string();
  if (!s) type_error(key, *n, "a string");
  return s->get();
}

std::string TomlReader::string(std::string_view key, std::string def, const std::vector<std::string>& allowed) {
  auto v = opt_string(key).value_or(std::move(def));
  if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), v) == allowed.end())
    fail(key, fmt::format("must be one of {}, got \"{}\"", join(allowed), v));
  return v;
}

std::string TomlReader::required_string(std::string_view key) {
  require(key, "a string");
  auto v = opt_string(key);
  if (v->empty()) fail(key, "must not be empty");
  return *v;
}

std::optional<std::array<int, 3>> TomlReader::opt_date(std::string_view key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  int y = 0, m = 0, d = 0;
  if (const auto* dt = n->as_date()) {
    y = dt->get().year, m = dt->get().month, d = dt->get().day;
  } else if (const auto* s = n->as_string()) {
    char tail = 0;
    if (std::sscanf(s->get().c_str(), "%d-%d-%d%c", &y, &m, &d, &tail) != 3)
      fail(key, fmt::format("must be a date YYYY-MM-DD, got \"{}\"", s->get()));
  } else {
    type_error(key, *n, "a date (2026-06-21 or \"2026-06-21\")");
  }
  static const int kDays[12] = {31, 29, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  if (y < 1800 || y > 2200) fail(key, fmt::format("year must be in [1800, 2200], got {}", y));
  if (m < 1 || m > 12) fail(key, fmt::format("month must be in [1, 12], got {}", m));
  const bool leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
  const int days = m == 2 ? (leap ? 29 : 28) : kDays[m - 1];
  if (d < 1 || d > days) fail(key, fmt::format("day must be in [1, {}] for month {} of {}, got {}", days, m, y, d));
  return std::array<int, 3>{y, m, d};
}

std::optional<double> TomlReader::opt_clock_time(std::string_view key) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  double h = 0, mi = 0, sec = 0;
  if (const auto* t = n->as_time()) {
    h = t->get().hour, mi = t->get().minute, sec = double(t->get().second) + 1e-9 * double(t->get().nanosecond);
  } else if (const auto* s = n->as_string()) {
    int hh = 0, mm = 0;
    double ss = 0;
    char tail = 0;
    const int got = std::sscanf(s->get().c_str(), "%d:%d:%lf%c", &hh, &mm, &ss, &tail);
    if (got != 2 && got != 3) fail(key, fmt::format("must be a time HH:MM or HH:MM:SS, got \"{}\"", s->get()));
    h = hh, mi = mm, sec = got == 3 ? ss : 0.0;
  } else {
    type_error(key, *n, "a time (17:30:00 or \"17:30\")");
  }
  if (h < 0 || h > 23 || mi < 0 || mi > 59 || sec < 0 || sec >= 60)
    fail(key, fmt::format("must be a time of day 00:00:00–23:59:59, got {:02.0f}:{:02.0f}:{:02.0f}", h, mi, sec));
  return h + mi / 60.0 + sec / 3600.0;
}

std::optional<Vec3d> TomlReader::opt_vec3(std::string_view key, double lo, double hi) {
  const toml::node* n = get(key);
  if (!n) return std::nullopt;
  const auto* a = n->as_array();
  if (!a || a->size() != 3) {
    if (!a) type_error(key, *n, "an array of three numbers");
    fail(key, fmt::format("must be an array of three numbers, got {} elements", a->size()));
  }
  Vec3d v;
  for (int i = 0; i < 3; ++i) {
    const auto& e = *a->get(size_t(i));
    if (!e.is_number()) fail(fmt::format("{}[{}]", key, i), fmt::format("must be a number, got {}", toml_type_name(e)));
    v[i] = as_number(key, e);
    if (!(v[i] >= lo && v[i] <= hi)) fail(fmt::format("{}[{}]", key, i), fmt::format("must be in {}, got {}", fmt_range(lo, hi, {}), v[i]));
  }
  return v;
}

Vec3d TomlReader::vec3(std::string_view key, Vec3d def, double lo, double hi) { return opt_vec3(key, lo, hi).value_or(def); }

Vec3d TomlReader::rgb(std::string_view key, Vec3d def, double lo, double hi, std::string_view unit) {
  const toml::node* n = m_table ? m_table->get(key) : nullptr;
  if (!n) return def;
  if (n->is_array()) return *opt_vec3(key, lo, hi);
  if (!n->is_number()) {
    m_used.emplace(key);
    type_error(key, *n, "a number or an array of three numbers (RGB)");
  }
  return Vec3d(number(key, def.x, lo, hi, unit));
}

Vec3d TomlReader::required_vec3(std::string_view key) {
  require(key, "an array of three numbers");
  return *opt_vec3(key);
}

std::vector<double> TomlReader::numbers(std::string_view key, double lo, double hi) {
  const toml::node* n = get(key);
  if (!n) return {};
  const auto* a = n->as_array();
  if (!a) type_error(key, *n, "an array of numbers");
  std::vector<double> out;
  for (size_t i = 0; i < a->size(); ++i) {
    const auto& e = *a->get(i);
    const std::string k = fmt::format("{}[{}]", key, i);
    if (!e.is_number()) fail(k, fmt::format("must be a number, got {}", toml_type_name(e)));
    const double v = as_number(k, e);
    if (!(v >= lo && v <= hi)) fail(k, fmt::format("must be in {}, got {}", fmt_range(lo, hi, {}), v));
    out.push_back(v);
  }
  return out;
}

std::pair<double, double> TomlReader::range(std::string_view key, std::pair<double, double> def, double min, double max) {
  if (!has(key)) {
    get(key);
    return def;
  }
  const auto v = numbers(key, min, max);
  if (v.size() != 2) fail(key, fmt::format("must be [lo, hi] (two numbers in [{}, {}]), got {} numbers", min, max, v.size()));
  if (v[0] > v[1]) fail(key, fmt::format("must be [lo, hi] with lo <= hi, got [{}, {}]", v[0], v[1]));
  return {v[0], v[1]};
}

std::vector<std::string> TomlReader::strings(std::string_view key, std::vector<std::string> def, const std::vector<std::string>& allowed) {
  const toml::node* n = get(key);
  if (!n) return def;
  const auto* a = n->as_array();
  if (!a) type_error(key, *n, "an array of strings");
  std::vector<std::string> out;
  for (size_t i = 0; i < a->size(); ++i) {
    const auto& e = *a->get(i);
    const std::string k = fmt::format("{}[{}]", key, i);
    if (!e.is_string()) fail(k, fmt::format("must be a string, got {}", toml_type_name(e)));
    std::string s = e.as_string()->get();
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), s) == allowed.end())
      fail(k, fmt::format("must be one of {}, got \"{}\"", join(allowed), s));
    out.push_back(std::move(s));
  }
  return out;
}

TomlReader TomlReader::table(std::string_view key) {
  const toml::node* n = get(key);
  if (!n) return TomlReader(nullptr, key_path(key), m_file);
  const auto* t = n->as_table();
  if (!t) type_error(key, *n, "a table");
  return TomlReader(t, key_path(key), m_file);
}

std::vector<TomlReader> TomlReader::tables(std::string_view key) {
  const toml::node* n = get(key);
  std::vector<TomlReader> out;
  if (!n) return out;
  const auto* a = n->as_array();
  if (!a) type_error(key, *n, "an array of tables");
  for (size_t i = 0; i < a->size(); ++i) {
    const std::string p = fmt::format("{}[{}]", key_path(key), i);
    const auto* t = a->get(i)->as_table();
    if (!t) throw KeyError(m_file, p, fmt::format("must be a table, got {}", toml_type_name(*a->get(i))));
    out.emplace_back(t, p, m_file);
  }
  return out;
}

void TomlReader::finish() const {
  if (!m_table) return;
  for (const auto& [k, v] : *m_table) {
    (void)v;
    if (!m_used.contains(k.str())) {
      for (const auto& u : m_used)
        if (edit_distance(k.str(), u) <= 2) fail(k.str(), fmt::format("unknown key (did you mean \"{}\"?)", u));
      std::string known;
      for (const auto& u : m_used) known += (known.empty() ? "" : ", ") + u;
      throw KeyError(m_file, key_path(k.str()), fmt::format("unknown key (known here: {})", known.empty() ? "none" : known));
    }
  }
}

}  // namespace wg::scene
