#include <worldgen/core/atomic_file.h>

#include <dirent.h>
#include <fcntl.h>
#include <stdio.h>  // renameat2
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <mutex>
#include <system_error>

#include <fmt/format.h>

#include <worldgen/core/error.h>

namespace wg {

namespace fs = std::filesystem;

namespace {

// The janitor (docs/decisions.md 57): a process of its own, started with the first temporary
// file, told through a pipe of each temporary's path as it is created ("fPATH\n"; "dPATH\n"
// for a staging folder of files) and as it is renamed or removed ("FPATH\n", "DPATH\n"). When the pipe closes — this process ended, however:
// an exit, a crash, kill -9 — it removes every temporary still named, so that no partial
// file outlives the process that wrote it. It is a grandchild (the child between exits at
// once, so nobody waits for it), ignores the terminal's signals, holds no other descriptor
// and uses only system calls and memory allocated before the fork.
constexpr size_t kMaxPending = 512, kMaxPath = 4096;

struct Janitor {
  std::mutex mutex;
  int fd = -1;  // the pipe's write end; -1: not started or not available
  bool tried = false;
  pid_t owner = 0;  // the process that started it: a forked child starts its own
  // the janitor's own memory, static so that it needs no allocation after the fork
  static inline char table[kMaxPending][kMaxPath];
  static inline char line[kMaxPath + 2];

  [[noreturn]] static void run(int in) {
    ::signal(SIGINT, SIG_IGN);
    ::signal(SIGTERM, SIG_IGN);
    ::signal(SIGHUP, SIG_IGN);
    ::signal(SIGPIPE, SIG_IGN);
    for (int f = 0; f < 1024; ++f)
      if (f != in) ::close(f);
    ::chdir("/");  // the paths are absolute; the working folder may be removed
    size_t len = 0;
    char c;
    // a slot: 'f' (a file) or 'd' (a folder of files), then the path; '\0' first: free
    for (;;) {
      const ssize_t n = ::read(in, &c, 1);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      if (c != '\n') {
        if (len < sizeof line - 1) line[len++] = c;
        continue;
      }
      line[len] = '\0';
      const char op = line[0];
      if (len > 2 && (op == 'f' || op == 'd')) {
        for (auto& slot : table)
          if (slot[0] == '\0') {
            const size_t copy = std::min(len, kMaxPath - 1);
            std::memcpy(slot, line, copy);
            slot[copy] = '\0';
            break;
          }
      } else if (len > 2 && (op == 'F' || op == 'D')) {
        line[0] = op == 'F' ? 'f' : 'd';
        for (auto& slot : table)
          if (std::strcmp(slot, line) == 0) slot[0] = '\0';
      }
      len = 0;
    }
    for (auto& slot : table)
      if (slot[0] == 'f') ::unlink(slot + 1);
    for (auto& slot : table) {
      if (slot[0] != 'd') continue;
      if (DIR* d = ::opendir(slot + 1)) {
        const int dfd = ::dirfd(d);
        while (const dirent* e = ::readdir(d))
          if (std::strcmp(e->d_name, ".") != 0 && std::strcmp(e->d_name, "..") != 0) ::unlinkat(dfd, e->d_name, 0);
        ::closedir(d);
      }
      ::rmdir(slot + 1);
    }
    ::_exit(0);
  }

  void start() {
    tried = true;
    int p[2];
    // both ends close on exec from the start: a program another thread starts between the
    // pipe and the fork does not hold the write end open (the janitor itself only forks)
    if (::pipe2(p, O_CLOEXEC) != 0) return;
    const pid_t child = ::fork();
    if (child < 0) {
      ::close(p[0]);
      ::close(p[1]);
      return;
    }
    if (child == 0) {
      ::close(p[1]);
      if (::fork() == 0) run(p[0]);
      ::_exit(0);
    }
    ::close(p[0]);
    int status = 0;
    while (::waitpid(child, &status, 0) < 0 && errno == EINTR) {
    }
    fd = p[1];
  }

  void tell(char op, const fs::path& path) {
    const std::string abs = fs::absolute(path).lexically_normal().string();
    if (abs.size() >= kMaxPath || abs.find('\n') != std::string::npos) return;
    const std::string msg = std::string(1, op) + abs + '\n';
    std::lock_guard lock(mutex);
    if (tried && owner != ::getpid()) {
      // a forked child: the inherited pipe is its parent's (closing our copy leaves theirs)
      if (fd >= 0) ::close(fd);
      fd = -1;
      tried = false;
    }
    if (!tried) {
      owner = ::getpid();
      start();
    }
    if (fd < 0) return;
    // one write per message: a pipe writes up to PIPE_BUF bytes whole, longer ones are
    // under the mutex anyway
    const char* at = msg.data();
    size_t left = msg.size();
    while (left > 0) {
      const ssize_t w = ::write(fd, at, left);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) {
        ::close(fd);
        fd = -1;
        return;
      }
      at += w;
      left -= size_t(w);
    }
  }
};

Janitor& janitor() {
  static Janitor* j = new Janitor;  // never destroyed: the pipe closes with the process
  return *j;
}

}  // namespace

AtomicFile::AtomicFile(fs::path target) : m_target(std::move(target)) {
  static std::atomic<unsigned> counter{0};
  auto stem = m_target.stem().string();
  auto name = fmt::format(".{}.tmp{}-{}{}", stem, ::getpid(), counter++, m_target.extension().string());
  m_temp = m_target.parent_path() / name;
  janitor().tell('f', m_temp);  // before anything is written to it
}

AtomicFile::~AtomicFile() {
  if (!m_committed) {
    std::error_code ec;
    fs::remove(m_temp, ec);
  }
  janitor().tell('F', m_temp);
}

void AtomicFile::commit() {
  std::error_code ec;
  fs::rename(m_temp, m_target, ec);
  if (ec) throw std::runtime_error(fmt::format("cannot move {} onto {}: {}", m_temp.string(), m_target.string(), ec.message()));
  m_committed = true;
}

RecycledFile::RecycledFile(fs::path target) : m_target(std::move(target)) {
  static std::atomic<unsigned> counter{0};
  m_spare = m_target.parent_path() /
            fmt::format(".{}.spare{}-{}{}", m_target.stem().string(), ::getpid(), counter++, m_target.extension().string());
  janitor().tell('f', m_spare);  // before anything is written to it
}

RecycledFile::~RecycledFile() {
  std::error_code ec;
  fs::remove(m_spare, ec);
  janitor().tell('F', m_spare);
}

std::fstream RecycledFile::open_spare() const {
  std::fstream out(m_spare, std::ios::binary | std::ios::in | std::ios::out);  // no truncation
  if (!out.is_open()) out.open(m_spare, std::ios::binary | std::ios::out);     // missing: created
  if (!out.is_open()) throw std::runtime_error(fmt::format("cannot write {}", m_target.string()));
  return out;
}

void RecycledFile::commit(uint64_t size) {
  std::error_code ec;
  if (fs::file_size(m_spare, ec) != size || ec) fs::resize_file(m_spare, size, ec);
  if (ec) throw std::runtime_error(fmt::format("cannot write {}: {}", m_target.string(), ec.message()));
  if (::renameat2(AT_FDCWD, m_spare.c_str(), AT_FDCWD, m_target.c_str(), RENAME_EXCHANGE) == 0) return;
  // no target yet (the first version), or a file system without exchange: a rename, after
  // which the next version starts a new spare
  fs::rename(m_spare, m_target, ec);
  if (ec) throw std::runtime_error(fmt::format("cannot move {} onto {}: {}", m_spare.string(), m_target.string(), ec.message()));
}

void adopt_temporary_folder(const fs::path& folder) { janitor().tell('d', folder); }

void release_temporary_folder(const fs::path& folder) { janitor().tell('D', folder); }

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
