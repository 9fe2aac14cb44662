// Atomic output: write to a temporary file beside the target, then rename over it, so a
// reader never sees a half-written file and a failure leaves nothing behind — a killed
// process included (docs/decisions.md 57).
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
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

/// @brief A file replaced again and again by a whole new version (a simulation's state after
/// each frame, tens of megabytes), atomically as AtomicFile does it, without a new file's
/// pages allocated and the old file's released each time (docs/decisions.md 81): each version
/// is written in place over a spare file beside the target (a temporary that the janitor
/// removes should the process end), which `commit` then exchanges with the target in one
/// atomic step (renameat2's RENAME_EXCHANGE), so that the spare holds the version before,
/// whose pages the next write reuses. Where the file system cannot exchange, `commit` renames
/// as AtomicFile does. The destructor removes the spare.
class RecycledFile {
 public:
  explicit RecycledFile(std::filesystem::path target);
  ~RecycledFile();
  RecycledFile(const RecycledFile&) = delete;
  RecycledFile& operator=(const RecycledFile&) = delete;

  /// @brief Where to write the next version: open it without truncating (`open_spare`),
  /// write from its start, then `commit(bytes written)`.
  const std::filesystem::path& spare_path() const { return m_spare; }
  const std::filesystem::path& target() const { return m_target; }
  /// @brief The spare opened for writing from its start, its old bytes kept until overwritten
  /// (created where missing). Throws std::runtime_error where it cannot be opened.
  std::fstream open_spare() const;
  /// @brief The spare cut to `size` bytes (a longer old version's tail), then made the target.
  /// Throws std::runtime_error on failure (the target then keeps its last version).
  void commit(uint64_t size);

 private:
  std::filesystem::path m_target, m_spare;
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
