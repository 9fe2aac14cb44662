// Atomic output survives the writer's death: a process killed (SIGKILL: no destructor, no
// atexit) while its temporary file, staging folder and a recycled file's spare exist leaves
// none of them behind; a recycled file's commits exchange whole versions.
#include <worldgen/core/atomic_file.h>

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>

#include <fmt/format.h>
#include <gtest/gtest.h>

namespace wg {
namespace {

namespace fs = std::filesystem;

bool gone_within(const fs::path& p, std::chrono::milliseconds limit) {
  const auto start = std::chrono::steady_clock::now();
  while (fs::exists(p)) {
    if (std::chrono::steady_clock::now() - start > limit) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

TEST(AtomicFile, CommitRenamesAndAnErrorRemoves) {
  const fs::path dir = fs::temp_directory_path() / fmt::format("wg_atomic_{}", ::getpid());
  fs::create_directories(dir);
  fs::path temp;
  {
    AtomicFile f(dir / "a.txt");
    temp = f.temp_path();
    std::ofstream(temp) << "whole";
    EXPECT_FALSE(fs::exists(dir / "a.txt"));
    f.commit();
  }
  EXPECT_FALSE(fs::exists(temp));
  std::ifstream in(dir / "a.txt");
  std::string s;
  in >> s;
  EXPECT_EQ(s, "whole");
  {
    AtomicFile f(dir / "b.txt");  // never committed: an exception's unwinding
    temp = f.temp_path();
    std::ofstream(temp) << "half";
  }
  EXPECT_FALSE(fs::exists(temp));
  EXPECT_FALSE(fs::exists(dir / "b.txt"));
  fs::remove_all(dir);
}

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

ino_t inode(const fs::path& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 ? st.st_ino : 0;
}

// Each commit makes the whole new version the target at once; the spare then holds the
// version before (the same inode, so the next write reuses its pages), cut to each new size.
TEST(RecycledFile, CommitsExchangeTheSpareWithTheTarget) {
  const fs::path dir = fs::temp_directory_path() / fmt::format("wg_recycled_{}", ::getpid());
  fs::create_directories(dir);
  const fs::path target = dir / "run.state";
  fs::path spare;
  {
    RecycledFile f(target);
    spare = f.spare_path();
    EXPECT_EQ(spare.parent_path(), dir);
    const auto version = [&](const std::string& text) {
      std::fstream out = f.open_spare();
      out << text;
      out.close();
      EXPECT_FALSE(fs::exists(target) && read_all(target) == text);  // not before the commit
      f.commit(text.size());
      EXPECT_EQ(read_all(target), text);
    };
    version("the first version, the longest of the three");
    EXPECT_FALSE(fs::exists(spare));  // no target to exchange with: renamed
    version("the second version");
    EXPECT_EQ(read_all(spare), "the first version, the longest of the three");
    const ino_t first = inode(spare);
    version("a third");  // over the first's file, its tail cut
    EXPECT_EQ(inode(target), first);
    EXPECT_EQ(read_all(spare), "the second version");
  }
  EXPECT_FALSE(fs::exists(spare));  // the destructor removes the spare
  EXPECT_EQ(read_all(target), "a third");
  fs::remove_all(dir);
}

TEST(AtomicFile, AKilledWriterLeavesNothingBehind) {
  const fs::path dir = fs::temp_directory_path() / fmt::format("wg_atomic_kill_{}", ::getpid());
  fs::create_directories(dir);
  const fs::path staging = dir / ".staging";
  const fs::path ready = dir / "ready";
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // the writer: a temporary half written, a staging folder with a finished file in it
    AtomicFile f(dir / "image.exr");
    std::ofstream(f.temp_path()) << "half an image";
    adopt_temporary_folder(staging);
    fs::create_directories(staging);
    write_file_atomic(staging / "done.vdb", "a whole staged file");
    // and a recycled file's spare, half written over the version before
    RecycledFile r(dir / "run.state");
    std::fstream(r.open_spare()) << "a whole state";
    r.commit(13);
    std::fstream(r.open_spare()) << "half";
    std::ofstream(dir / "spare") << r.spare_path().string();
    std::ofstream(ready) << f.temp_path().string();
    for (;;) ::pause();
  }
  while (!fs::exists(ready) || fs::file_size(ready) == 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::string temp;
  std::getline(std::ifstream(ready), temp);
  ASSERT_TRUE(fs::exists(temp));
  ASSERT_TRUE(fs::exists(staging / "done.vdb"));
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_TRUE(gone_within(temp, std::chrono::seconds(5))) << temp;
  EXPECT_TRUE(gone_within(staging, std::chrono::seconds(5))) << staging;
  std::string spare;
  std::getline(std::ifstream(dir / "spare"), spare);
  EXPECT_TRUE(gone_within(spare, std::chrono::seconds(5))) << spare;
  EXPECT_EQ(read_all(dir / "run.state"), "a whole state");  // the last committed version stays
  EXPECT_FALSE(fs::exists(dir / "image.exr"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace wg
