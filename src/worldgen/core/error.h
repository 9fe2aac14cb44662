// Errors: user errors are exceptions with context (file, key path, value, allowed range);
// invariants are WG_CHECK (always on) and WG_DCHECK (debug builds only). The library never
// calls exit(): a Python host must survive a bad scene file.
#pragma once

#include <stdexcept>
#include <string>

#include <fmt/format.h>

namespace wg {

/// @brief Anything wrong with what the user gave us (scene file, image, argument). Exit 2.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

/// @brief A bad value at a known place: `file: key: message`.
class KeyError : public InputError {
 public:
  KeyError(std::string file, std::string key, const std::string& message)
      : InputError(fmt::format("{}: {}: {}", file, key, message)),
        m_file(std::move(file)), m_key(std::move(key)) {}
  const std::string& file() const { return m_file; }
  const std::string& key() const { return m_key; }

 private:
  std::string m_file, m_key;
};

/// @brief A request that would exceed a resource budget (memory). Also exit 2: the input asks too much.
class BudgetError : public InputError {
 public:
  using InputError::InputError;
};

/// @brief Work stopped by the user's cancel hook.
class Cancelled : public std::runtime_error {
 public:
  Cancelled() : std::runtime_error("cancelled") {}
};

/// @brief A broken invariant: a bug in World Generator, never the user's fault. Exit 1.
class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

[[noreturn]] void check_failed(const char* expr, const char* file, int line, const std::string& msg);

}  // namespace wg

#define WG_CHECK(cond)                                               \
  do {                                                               \
    if (!(cond)) ::wg::check_failed(#cond, __FILE__, __LINE__, {});  \
  } while (0)
#define WG_CHECK_MSG(cond, ...)                                                        \
  do {                                                                                 \
    if (!(cond)) ::wg::check_failed(#cond, __FILE__, __LINE__, fmt::format(__VA_ARGS__)); \
  } while (0)
#ifndef NDEBUG
#define WG_DCHECK(cond) WG_CHECK(cond)
#else
#define WG_DCHECK(cond) \
  do {                  \
  } while (0)
#endif
