// What every fuzz target shares: an input is either accepted or refused with an InputError
// whose message is bounded and names the source; anything else (another exception, a crash,
// a sanitizer report) is a finding. Inputs that need a file are written to one per process.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include <worldgen/core/error.h>
#include <worldgen/core/message.h>

namespace wg::fuzz {

inline std::string_view bytes(const uint8_t* data, size_t size) { return {reinterpret_cast<const char*>(data), size}; }

/// The refusal must name the source and stay within the message bound once printed.
inline void check_refusal(const InputError& e, const std::string& source) {
  const std::string what = e.what();
  if (what.find(source) == std::string::npos) {
    std::fprintf(stderr, "refusal does not name %s: %s\n", source.c_str(), printable(what).c_str());
    std::abort();
  }
  if (printable(what).size() > kMessageMax + 64) {
    std::fprintf(stderr, "message longer than the bound\n");
    std::abort();
  }
}

/// A file holding the input, named with the given extension, in a folder of this process.
inline std::filesystem::path input_file(std::string_view content, const std::string& ext) {
  static const std::filesystem::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    auto d = std::filesystem::path(tmp ? tmp : "/tmp") / ("wg_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  const auto p = dir / ("input" + ext);
  std::ofstream(p, std::ios::binary | std::ios::trunc).write(content.data(), std::streamsize(content.size()));
  return p;
}

}  // namespace wg::fuzz
