// A parameter struct's validate() reports the offending field by its scene key name, so the
// scene layer can prefix the key path ("volume[2].fbm.weights[3]") and the file.
#pragma once

#include <string>

#include <worldgen/core/error.h>

namespace wg {

class ParamError : public InputError {
 public:
  ParamError(std::string field, std::string message)
      : InputError(field + ": " + message), m_field(std::move(field)), m_message(std::move(message)) {}
  const std::string& field() const { return m_field; }
  const std::string& message() const { return m_message; }

 private:
  std::string m_field, m_message;
};

/// @brief Throws ParamError unless lo <= v <= hi (NaN fails).
template <typename T>
void require_range(const char* field, T v, T lo, T hi) {
  if (!(v >= lo && v <= hi)) throw ParamError(field, fmt::format("must be in [{}, {}], got {}", lo, hi, v));
}

}  // namespace wg
