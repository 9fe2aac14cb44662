// Untrusted .vdb files read in a child process (docs/decisions.md 56). OpenVDB's reader
// trusts the lengths and counts in a file: corrupt bytes make it allocate what a length
// field says, read past its buffers or dereference garbage, so a damaged cache could take
// down the user's process. Here the parent checks what it can without OpenVDB (the file's
// layout: check_header(), the grids' recorded memory against the budget), then forks; the
// child reads the file under an address-space limit, reads the grids and writes them back
// through a pipe as an OpenVDB stream it made itself from sound grids, which the parent
// reads. Whatever the child dies of (a signal, an exception, running out of its memory, a
// hang past the time limit) the parent reports as `FILE: corrupt or unreadable OpenVDB file
// (…)`, an InputError, with the child's text quoted and bounded.
//
// The child only reads and writes OpenVDB's serial I/O paths and leaves with _exit(): no
// TBB work, no atexit handlers, no Python, so forking a threaded process is safe for it.
#include <worldgen/volume/grids_impl.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <optional>
#include <string_view>
#include <sstream>

#include <openvdb/io/File.h>
#include <openvdb/io/Stream.h>
#include <openvdb/math/Maps.h>

#include <worldgen/core/error.h>
#include <worldgen/core/message.h>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define WG_SANITIZED_RUNTIME 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define WG_SANITIZED_RUNTIME 1
#endif
#endif

namespace wg::volume {

namespace fs = std::filesystem;

namespace {

constexpr uint32_t kVdbMagic = 0x56444220;  // "VDB " as OpenVDB writes it (io/Archive.cc)
// the oldest file format version OpenVDB 10 reads (OPENVDB_FILE_VERSION_ROOTNODE_MAP)
constexpr uint32_t kOldestVersion = 213;

// What the child writes first: the rest is an OpenVDB stream (Ok), or a message.
enum Status : char { Ok = 'K', Corrupt = 'C', Refused = 'R' };

[[noreturn]] void corrupt(const std::string& file, const std::string& why) {
  throw InputError(fmt::format("{}: corrupt or unreadable OpenVDB file ({})", file, why));
}

// Bounded reads of a file's header fields: every length and count is checked against the
// bytes the file has left before it is believed.
struct HeaderReader {
  std::istream& in;
  uint64_t size;
  const std::string& file;

  uint64_t at() { return uint64_t(in.tellg()); }
  uint64_t left() { return size - std::min(size, at()); }
  void need(uint64_t n, const char* what) {
    if (n > left()) corrupt(file, fmt::format("{} at byte {} needs {} bytes, the file has {} left", what, at(), n, left()));
  }
  template <class T>
  T get(const char* what) {
    need(sizeof(T), what);
    T v{};
    in.read(reinterpret_cast<char*>(&v), sizeof v);
    return v;
  }
  std::string string(const char* what, uint64_t max = 1 << 20) {
    const uint32_t n = get<uint32_t>(what);
    if (n > max) corrupt(file, fmt::format("{} at byte {} claims {} bytes (at most {})", what, at() - 4, n, max));
    need(n, what);
    std::string s(n, '\0');
    in.read(s.data(), n);
    return s;
  }
  void seek(uint64_t pos, const char* what) {
    if (pos > size) corrupt(file, fmt::format("{} points to byte {}, past the end of the file ({} bytes)", what, pos, size));
    in.clear();
    in.seekg(std::streamoff(pos));
  }

  // A MetaMap: a count, then per entry a name, a registered type name and a sized value.
  // Returns the value of an int64 entry named `wanted`, if there is one.
  std::optional<int64_t> metamap(const char* what, const std::string& wanted = {}) {
    const int32_t count = get<int32_t>(what);
    if (count < 0 || uint64_t(count) > left() / 12)
      corrupt(file, fmt::format("{} claims {} entries, more than the file's {} remaining bytes can hold", what, count, left()));
    std::optional<int64_t> found;
    for (int32_t n = 0; n < count; ++n) {
      const std::string name = string("a metadata name", 4096);
      const std::string type = string("a metadata type name", 256);
      if (name.empty()) corrupt(file, fmt::format("{}: an entry without a name", what));
      if (!openvdb::Metadata::isRegisteredType(type))
        corrupt(file, fmt::format("{}: entry '{}' has the unknown type '{}'", what, quote(name, 64), quote(type, 64)));
      const uint32_t bytes = get<uint32_t>("a metadata value's size");
      need(bytes, "a metadata value");
      if (!wanted.empty() && name == wanted && type == "int64" && bytes == 8) {
        found = get<int64_t>("a metadata value");
      } else if (type == "__delayedload" && bytes >= 4) {
        // one entry per leaf node, each with a 64-byte value mask in the file: more entries
        // than the file has bytes is a corrupt count OpenVDB would allocate for
        const uint32_t leaves = get<uint32_t>("the delayed-load metadata's count");
        if (leaves > size) corrupt(file, fmt::format("{}: the delayed-load metadata claims {} leaf nodes in a {}-byte file", what, leaves, size));
        in.seekg(std::streamoff(bytes - 4), std::ios::cur);
      } else {
        in.seekg(std::streamoff(bytes), std::ios::cur);
      }
    }
    return found;
  }
};

struct HeaderFacts {
  uint64_t grid_bytes = 0;  // the grids' recorded in-memory size (file_mem_bytes), summed
};

// What can be checked of an OpenVDB file without OpenVDB's reader (the layout of
// io/Archive.cc, File.cc and GridDescriptor.cc): magic number, versions, the file's and each
// grid's metadata, the grid descriptors' names, registered types and offsets, each grid's
// transform type. A file that passes may still be corrupt further in (its trees and
// compressed buffers): that is the child's to find.
HeaderFacts check_header(std::istream& is, uint64_t size, const std::string& f, const std::string* grid) {
  HeaderReader r{is, size, f};
  HeaderFacts facts;
  if (size < 12) corrupt(f, fmt::format("{} bytes, shorter than an OpenVDB header", size));
  const int64_t magic = r.get<int64_t>("the magic number");
  if (uint32_t(magic) != kVdbMagic) throw InputError(fmt::format("{}: not an OpenVDB file (no VDB magic number at its start)", f));
  const uint32_t version = r.get<uint32_t>("the file format version");
  if (version < kOldestVersion || version > openvdb::OPENVDB_FILE_VERSION)
    corrupt(f, fmt::format("file format version {}; this OpenVDB reads {} to {}", version, kOldestVersion, openvdb::OPENVDB_FILE_VERSION));
  const uint32_t major = r.get<uint32_t>("the library version"), minor = r.get<uint32_t>("the library version");
  if (major > 1000 || minor > 1000) corrupt(f, fmt::format("library version {}.{}", major, minor));
  const char offsets = r.get<char>("the grid offsets flag");
  if (offsets != 0 && offsets != 1) corrupt(f, fmt::format("grid offsets flag {}", int(offsets)));
  if (version >= 220 && version < 222) r.get<char>("the compression flag");
  // the UUID: 36 ASCII characters since format 218, 16 raw bytes before
  const size_t uuid_size = version >= 218 ? 36 : 16;
  r.need(uuid_size, "the file's UUID");
  std::string uuid(uuid_size, '\0');
  is.read(uuid.data(), std::streamsize(uuid_size));
  if (version >= 218)
    for (char c : uuid)
      if (!std::isxdigit(static_cast<unsigned char>(c)) && c != '-') corrupt(f, fmt::format("file UUID '{}'", quote(uuid)));
  r.metamap("the file's metadata");
  if (offsets == 0) return facts;  // grids follow one another without descriptors: the child reads them
  const int32_t count = r.get<int32_t>("the grid count");
  if (count < 0 || uint64_t(count) > r.left() / 36)
    corrupt(f, fmt::format("{} grids claimed, more than the file's {} remaining bytes can hold", count, r.left()));
  const uint64_t body = r.at();
  uint64_t next = body;
  for (int32_t n = 0; n < count; ++n) {
    r.seek(next, "a grid descriptor");
    const std::string name = r.string("a grid name", 4096);
    std::string type = r.string("a grid type name", 256);
    if (const auto half = type.find("_HalfFloat"); half != std::string::npos) type.erase(half);
    if (!openvdb::GridBase::isRegistered(type))
      corrupt(f, fmt::format("grid '{}' has the unregistered type '{}'", quote(name, 64), quote(type, 64)));
    if (version >= 216) r.string("a grid's instance parent name", 4096);
    const int64_t grid_pos = r.get<int64_t>("a grid's offset"), block_pos = r.get<int64_t>("a grid's offset"),
                  end_pos = r.get<int64_t>("a grid's offset");
    const int64_t here = int64_t(r.at());
    if (!(here <= grid_pos && grid_pos <= block_pos && block_pos <= end_pos && uint64_t(end_pos) <= size))
      corrupt(f, fmt::format("grid '{}' claims bytes {} .. {} .. {} of a {}-byte file", quote(name, 64), grid_pos, block_pos, end_pos, size));
    next = uint64_t(end_pos);
    // the grid's own header at its offset: compression flags, metadata, transform type (the
    // layout of files since format 222, OpenVDB 2; older ones are the child's to read)
    if (version < 222) continue;
    r.seek(uint64_t(grid_pos), "a grid's offset");
    {
      const uint32_t compression = r.get<uint32_t>("a grid's compression flags");
      if (compression > 0x7) corrupt(f, fmt::format("grid '{}' has compression flags {:#x}", quote(name, 64), compression));
    }
    const auto mem = r.metamap("a grid's metadata", openvdb::GridBase::META_FILE_MEM_BYTES);
    if (!grid || name == *grid) facts.grid_bytes += uint64_t(std::max<int64_t>(0, mem.value_or(0)));
    const std::string map = r.string("a grid's transform type", 256);
    if (!openvdb::math::MapRegistry::isRegistered(map))
      corrupt(f, fmt::format("grid '{}' has the unknown transform '{}'", quote(name, 64), quote(map, 64)));
  }
  return facts;
}

HeaderFacts precheck(const fs::path& path, const std::string* grid) {
  const std::string f = path.string();
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(fmt::format("{}: no such file", f));
  if (!fs::is_regular_file(path, ec)) throw InputError(fmt::format("{}: not a regular file", f));
  const uint64_t size = fs::file_size(path, ec);
  std::ifstream in(path, std::ios::binary);
  if (!in || ec) throw InputError(fmt::format("{}: cannot open it", f));
  return check_header(in, size, f, grid);
}

bool write_all(int fd, const char* p, size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= size_t(w);
  }
  return true;
}

[[noreturn]] void child_exit(int fd, Status s, const std::string& text) {
  const char c = char(s);
  write_all(fd, &c, 1);
  write_all(fd, text.data(), s == Ok ? text.size() : std::min(text.size(), size_t(4096)));
  ::_exit(s == Ok ? 0 : 2);
}

// An ostream's buffer over a pipe.
class FdBuffer final : public std::streambuf {
 public:
  explicit FdBuffer(int fd) : m_fd(fd) { setp(m_buf, m_buf + sizeof m_buf); }
  ~FdBuffer() override { sync(); }

 protected:
  int_type overflow(int_type c) override {
    if (sync() != 0) return traits_type::eof();
    if (!traits_type::eq_int_type(c, traits_type::eof())) sputc(traits_type::to_char_type(c));
    return traits_type::not_eof(c);
  }
  int sync() override {
    const bool ok = write_all(m_fd, pbase(), size_t(pptr() - pbase()));
    setp(m_buf, m_buf + sizeof m_buf);
    return ok ? 0 : -1;
  }

 private:
  int m_fd;
  char m_buf[1 << 16];
};

extern "C" void __sanitizer_set_death_callback(void (*)(void)) __attribute__((weak));

// The child: everything that parses the file's bytes.
[[noreturn]] void child(int fd, const fs::path& path, const std::string* grid, uint64_t budget) {
  // it dies of what it dies of: no inherited crash handler (a sanitizer's, libFuzzer's, a
  // host's fault handler) reports or outlives it
  for (int sig : {SIGSEGV, SIGBUS, SIGABRT, SIGFPE, SIGILL, SIGTRAP}) ::signal(sig, SIG_DFL);
  if (__sanitizer_set_death_callback) __sanitizer_set_death_callback(nullptr);
#ifndef WG_SANITIZED_RUNTIME
  if (budget > 0) {
    // room for the grids (their stream goes out as it is written) on top of what the process maps now
    uint64_t mapped = 0;
    if (std::ifstream statm("/proc/self/statm"); statm >> mapped) mapped *= uint64_t(::sysconf(_SC_PAGESIZE));
    const rlimit lim{rlim_t(mapped + budget + (uint64_t(512) << 20)), rlim_t(mapped + budget + (uint64_t(512) << 20))};
    ::setrlimit(RLIMIT_AS, &lim);
  }
#endif
  try {
    openvdb::io::File in(path.string());
    in.open(false);  // no delayed loading: the file is read now, in here
    openvdb::GridPtrVecPtr metas = in.readAllGridMetadata();  // unregistered grid types throw here
    openvdb::GridPtrVec wanted;  // (their recorded memory was checked against the budget by the parent)
    for (const auto& m : *metas)
      if (!grid || m->getName() == *grid) wanted.push_back(m);
    if (grid && wanted.empty()) {
      std::string names;
      for (const auto& m : *metas) names += (names.empty() ? "" : ", ") + quote(m->getName(), 64);
      child_exit(fd, Refused, fmt::format("no grid named '{}' (grids: {})", quote(*grid), names.empty() ? "none" : names));
    }
    openvdb::GridPtrVec grids;
    for (const auto& m : wanted) grids.push_back(in.readGrid(m->getName()));
    openvdb::MetaMap::Ptr file_meta = in.getMetadata();
    const std::string version = in.version();
    in.close();
    // straight into the pipe (no second copy of the grids in memory)
    const char ok = Ok;
    if (!write_all(fd, &ok, 1)) ::_exit(2);
    FdBuffer buf(fd);
    std::ostream os(&buf);
    {
      openvdb::io::Stream out(os);
      out.setCompression(openvdb::io::COMPRESS_ACTIVE_MASK);
      file_meta->insertMeta("worldgen:file_version", openvdb::StringMetadata(version));
      out.write(grids, *file_meta);
    }
    os.flush();
    ::_exit(os ? 0 : 2);
  } catch (const std::bad_alloc&) {
    child_exit(fd, Corrupt, "too large or corrupt: out of memory while reading it");
  } catch (const std::exception& e) {
    child_exit(fd, Corrupt, e.what());
  } catch (...) {
    child_exit(fd, Corrupt, "an unknown error");
  }
}

}  // namespace

void check_vdb_header(std::string_view bytes, const std::string& name) {
  ensure_openvdb();
  std::istringstream is{std::string(bytes), std::ios::binary};
  check_header(is, bytes.size(), name, nullptr);
}

UntrustedVdb read_untrusted_vdb(const fs::path& path, const std::string* grid, uint64_t budget) {
  ensure_openvdb();
  const std::string f = path.string();
  const HeaderFacts facts = precheck(path, grid);
  if (budget > 0 && facts.grid_bytes > budget)
    throw InputError(fmt::format("{}: its grids need {:.1f} MiB in memory, above the budget of {:.1f} MiB", f,
                                 double(facts.grid_bytes) / 1048576.0, double(budget) / 1048576.0));
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error(fmt::format("{}: pipe: {}", f, std::strerror(errno)));
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw std::runtime_error(fmt::format("{}: fork: {}", f, std::strerror(errno)));
  }
  if (pid == 0) {
    ::close(fds[0]);
    // what a dying reader prints (glibc's "double free or corruption") is not the user's to see
    if (const int null = ::open("/dev/null", O_WRONLY); null >= 0) ::dup2(null, 2);
    try {
      child(fds[1], path, grid, budget);
    } catch (...) {
      ::_exit(3);
    }
  }
  ::close(fds[1]);
  // read everything the child sends, up to the budget and the time limit
  std::error_code ec;
  const uint64_t file_size = fs::file_size(path, ec);
  const auto limit = std::chrono::seconds(30 + int64_t(file_size / (20u << 20)));
  const auto start = std::chrono::steady_clock::now();
  const uint64_t max_bytes = budget > 0 ? 3 * budget + (uint64_t(64) << 20) : UINT64_MAX;
  std::string got;
  std::string failure;
  char buf[1 << 16];
  for (;;) {
    const auto left = limit - (std::chrono::steady_clock::now() - start);
    if (left <= std::chrono::seconds(0)) {
      failure = fmt::format("the reader did not finish in {} s", limit.count());
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int r = ::poll(&p, 1, int(std::chrono::duration_cast<std::chrono::milliseconds>(left).count()));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) continue;
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    if (got.size() + size_t(n) > max_bytes) {
      failure = "its grids are larger than the memory budget";
      break;
    }
    got.append(buf, size_t(n));
  }
  ::close(fds[0]);
  if (!failure.empty()) ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!failure.empty()) corrupt(f, failure);
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    const char* name = ::sigdescr_np(sig);
    corrupt(f, fmt::format("the reader was stopped by signal {}{}{}", sig, name ? ", " : "", name ? name : ""));
  }
  const std::string text = got.size() > 1 ? got.substr(1) : std::string();
  if (got.empty() || !WIFEXITED(status)) corrupt(f, fmt::format("the reader ended with status {} and no answer", WEXITSTATUS(status)));
  if (got[0] == Refused) throw InputError(fmt::format("{}: {}", f, text));
  if (got[0] != Ok || WEXITSTATUS(status) != 0) corrupt(f, quote(text));
  // the grids, from the stream the child made of them
  UntrustedVdb out;
  std::istringstream is(text, std::ios::binary);
  // read now, not delayed: a delay-loading Stream copies the bytes to a temporary file that it
  // deletes with itself, and maps it by name only when a leaf is first read — by then another
  // read's temporary may have the same name (two bricks' grids read in turn held each other's
  // voxels)
  openvdb::io::Stream in(is, /*delayLoad=*/false);
  out.grids = *in.getGrids();
  out.meta = in.getMetadata();
  if (const auto v = out.meta->getMetadata<openvdb::StringMetadata>("worldgen:file_version")) out.version = v->value();
  out.meta->removeMeta("worldgen:file_version");
  return out;
}

}  // namespace wg::volume
