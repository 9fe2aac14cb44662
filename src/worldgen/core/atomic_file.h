// Atomic output: write to a temporary file beside the target, then rename over it, so a
// reader never sees a half-written file and a failure leaves nothing behind — a killed
// process included (docs/decisions.md 57).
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

/// @brief A staging folder of files this process is writing: should the process end before
/// release_temporary_folder(folder) — a crash, kill -9 — the folder's files and the folder
/// are removed (by the janitor process, atomic_file.cpp). AtomicFile's temporaries are
/// covered the same way without a call.
void adopt_temporary_folder(const std::filesystem::path& folder);
void release_temporary_folder(const std::filesystem::path& folder);

/// @brief Write a whole string to `target` atomically.
void write_file_atomic(const std::filesystem::path& target, const std::string& contents);

}  // namespace wg
