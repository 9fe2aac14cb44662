#include <worldgen/core/atomic_file.h>

#include <atomic>
#include <fstream>
#include <system_error>

#include <fmt/format.h>
#include <unistd.h>

#include <worldgen/core/error.h>

namespace wg {

namespace fs = std::filesystem;

AtomicFile::AtomicFile(fs::path target) : m_target(std::move(target)) {
  static std::atomic<unsigned> counter{0};
  auto stem = m_target.stem().string();
  auto name = fmt::format(".{}.tmp{}-{}{}", stem, ::getpid(), counter++, m_target.extension().string());
  m_temp = m_target.parent_path() / name;
}

AtomicFile::~AtomicFile() {
  if (!m_committed) {
    std::error_code ec;
    fs::remove(m_temp, ec);
  }
}

void AtomicFile::commit() {
  std::error_code ec;
  fs::rename(m_temp, m_target, ec);
  if (ec) throw std::runtime_error(fmt::format("cannot move {} onto {}: {}", m_temp.string(), m_target.string(), ec.message()));
  m_committed = true;
}

void write_file_atomic(const fs::path& target, const std::string& contents) {
  AtomicFile file(target);
  {
    std::ofstream out(file.temp_path(), std::ios::binary);
    out.write(contents.data(), std::streamsize(contents.size()));
    out.close();
    if (!out) throw std::runtime_error(fmt::format("cannot write {}", target.string()));
  }
  file.commit();
}

}  // namespace wg
