// Checked atomic file output: the target is the old or the new file, never a
// torn one; failures name the file and the reason.
#include "safeprio/optimize/file_output.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace safeprio::optimize {
namespace {

namespace fs = std::filesystem;

fs::path fresh(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("safeprio_file_output_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(WriteFileAtomic, ReplacesTheFileAndLeavesNoTemporary) {
  const fs::path dir = fresh("replace");
  write_file_atomic(dir / "a.txt", "first\n");
  write_file_atomic(dir / "a.txt", std::string(100000, 'x'), Durability::kSync);
  EXPECT_EQ(read(dir / "a.txt"), std::string(100000, 'x'));
  EXPECT_FALSE(fs::exists(dir / "a.txt.tmp"));
}

TEST(WriteFileAtomic, InjectedFailureNamesTheFileAndKeepsThePreviousOne) {
  const fs::path dir = fresh("inject");
  write_file_atomic(dir / "b.json", "old");
  ::setenv("SAFEPRIO_FAIL_WRITE", "b.json", 1);
  try {
    write_file_atomic(dir / "b.json", "new");
    ADD_FAILURE() << "expected a WriteError";
  } catch (const WriteError& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "b.json.tmp").string() + ": cannot write: No space left on device");
  }
  // Other files are not affected.
  write_file_atomic(dir / "c.json", "fine");
  ::unsetenv("SAFEPRIO_FAIL_WRITE");
  EXPECT_EQ(read(dir / "b.json"), "old");
  EXPECT_FALSE(fs::exists(dir / "b.json.tmp"));
  EXPECT_EQ(read(dir / "c.json"), "fine");
}

TEST(WriteFileAtomic, MissingFolderAndDevFullAreWriteErrors) {
  const fs::path dir = fresh("missing");
  EXPECT_THROW(write_file_atomic(dir / "no" / "such" / "file", "x"), WriteError);
  if (fs::exists("/dev/full")) {
    AppendFile full("/dev/full", false);
    try {
      full.append("x");
      ADD_FAILURE() << "expected a WriteError";
    } catch (const WriteError& e) {
      EXPECT_EQ(std::string(e.what()), "/dev/full: cannot write: No space left on device");
    }
  }
}

TEST(AppendFile, AppendsAndTruncates) {
  const fs::path dir = fresh("append");
  {
    AppendFile log(dir / "log.csv", true);
    log.append("a\n");
    log.append("b\n");
    log.sync();
  }
  {
    AppendFile log(dir / "log.csv", false);
    log.append("c\n");
  }
  EXPECT_EQ(read(dir / "log.csv"), "a\nb\nc\n");
  AppendFile again(dir / "log.csv", true);
  EXPECT_EQ(read(dir / "log.csv"), "");
}

}  // namespace
}  // namespace safeprio::optimize
