// Atomic output: write to a temporary file beside the target, then rename over it, so a
// reader never sees a half-written file and a failure leaves nothing behind.
#pragma once

#include <filesystem>
#include <string>

namespace wg {

/// @brief A temporary path beside `target`; `commit()` renames it onto the target, the
/// destructor removes it if commit never happened (error, exception, cancel).
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  /// @brief Where to write. Its extension is the target's, so extension-driven writers
  /// (OpenImageIO) pick the right format.
  const std::filesystem::path& temp_path() const { return m_temp; }
  const std::filesystem::path& target() const { return m_target; }
  /// @brief Rename the temporary onto the target. Throws std::runtime_error on failure.
  void commit();

 private:
  std::filesystem::path m_target, m_temp;
  bool m_committed = false;
};

/// @brief Write a whole string to `target` atomically.
void write_file_atomic(const std::filesystem::path& target, const std::string& contents);

}  // namespace wg
