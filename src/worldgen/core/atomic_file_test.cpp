// Atomic output survives the writer's death: a process killed (SIGKILL: no destructor, no
// atexit) while its temporary file and staging folder exist leaves neither behind.
#include <worldgen/core/atomic_file.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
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
  EXPECT_FALSE(fs::exists(dir / "image.exr"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace wg
