#include "spir/util/file.h"
#include "spir/util/utf8.h"

#include "test_support.h"

#include <gtest/gtest.h>

#include <sys/stat.h>

#include <chrono>
#include <fstream>
#include <future>
#include <iterator>
#include <sstream>

namespace spir {
namespace {

namespace fs = std::filesystem;

// The refusal's problem, or "" when the read succeeded.
std::string refusal(const fs::path& path, std::uintmax_t limit) {
  try {
    readBoundedFile(path, limit);
    return "";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), path.string());
    return e.problem();
  }
}

void writeBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
  ASSERT_TRUE(out.good());
}

TEST(BoundedFile, ReadsARegularFileWithinItsLimitWhole) {
  const fs::path file = test::scratchPath("bounded.bin");
  const std::string bytes("a\0b\r\nc", 6);
  writeBytes(file, bytes);
  EXPECT_EQ(readBoundedFile(file, 6), bytes);  // the limit is inclusive
  EXPECT_EQ(checkBoundedFile(file, 100), 6u);
  fs::remove(file);
}

TEST(BoundedFile, RefusesAFileOverItsLimitUnread) {
  const fs::path file = test::scratchPath("bounded_big.bin");
  writeBytes(file, std::string(1001, 'x'));
  EXPECT_EQ(refusal(file, 1000), "larger than the 1000-byte limit");
  fs::remove(file);
}

TEST(BoundedFile, RefusesAFifoWithoutBlocking) {
  const fs::path fifo = test::scratchPath("bounded.urdf");
  fs::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // Opening a FIFO with no writer blocks for ever; the refusal must come first.
  auto result = std::async(std::launch::async, [&] { return refusal(fifo, 1 << 20); });
  ASSERT_EQ(result.wait_for(std::chrono::seconds(5)), std::future_status::ready)
      << "readBoundedFile blocked on a FIFO";
  EXPECT_EQ(result.get(), "not a regular file");
  fs::remove(fifo);
}

TEST(BoundedFile, RefusesDevZero) {
  EXPECT_EQ(refusal("/dev/zero", 1 << 20), "not a regular file");
}

TEST(BoundedFile, RefusesADirectory) {
  EXPECT_EQ(refusal(testing::TempDir(), 1 << 20), "not a regular file");
}

TEST(BoundedFile, RefusesAMissingFile) {
  EXPECT_EQ(refusal(test::scratchPath("no_such_file.yaml"), 1 << 20), "no such file");
}

TEST(BoundedFile, InputErrorNamesSourceLineAndKey) {
  const InputError e("robot.yaml", 7, "kinematics.wheelbase", "must be positive");
  EXPECT_STREQ(e.what(), "robot.yaml:7: kinematics.wheelbase: must be positive");
  EXPECT_STREQ(InputError("a.csv", 0, "", "empty").what(), "a.csv: empty");
  EXPECT_STREQ(InputError("", 0, "", "bad").what(), "bad");
}

TEST(AtomicWrite, ReplacesTheTargetWholeAndLeavesNoTemporary) {
  const fs::path dir = test::scratchPath("atomic_dir");
  fs::remove_all(dir);
  fs::create_directories(dir);
  writeFileAtomically(dir / "out.txt", "first");
  writeFileAtomically(dir / "out.txt", "second");
  EXPECT_EQ(readBoundedFile(dir / "out.txt", 100), "second");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  fs::remove_all(dir);
}

TEST(AtomicWrite, AFailedWriteThrowsAndLeavesNothing) {
  const fs::path dir = test::scratchPath("atomic_missing");
  fs::remove_all(dir);
  EXPECT_THROW(writeFileAtomically(dir / "out.txt", "x"), std::runtime_error);
  EXPECT_FALSE(fs::exists(dir));
}

// A temporary renamed over a device would replace it (as root, /dev is
// writable): a target that is not a regular file is refused instead.
TEST(AtomicWrite, ATargetThatIsNotARegularFileIsRefusedNotReplaced) {
  EXPECT_THROW(writeFileAtomically("/dev/null", "x"), std::runtime_error);
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
  EXPECT_THROW(writeFileAtomically(testing::TempDir(), "x"), std::runtime_error);
  EXPECT_TRUE(fs::is_directory(testing::TempDir()));
}

// claimOutput's refusal, or "free" / "replace" when it allows the output.
std::string claim(const fs::path& path, bool force) {
  const auto is_log = [](const fs::path& p) { return fs::exists(p / "manifest.yaml"); };
  try {
    return claimOutput(path, force, "--out", "a spir log", is_log) ? "replace" : "free";
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
}

TEST(Output, NothingOrAnEmptyFolderIsFreeAnEarlierOutputNeedsForceOtherFilesNever) {
  const fs::path dir = test::scratchPath("claim_output");
  fs::remove_all(dir);
  EXPECT_EQ(claim(dir, false), "free");
  fs::create_directories(dir);
  EXPECT_EQ(claim(dir, false), "free");
  writeFileAtomically(dir / "manifest.yaml", "version: 2\n");
  EXPECT_EQ(claim(dir, false),
            "--out " + dir.string() + ": exists (--force replaces an earlier spir log)");
  EXPECT_EQ(claim(dir, true), "replace");
  fs::remove(dir / "manifest.yaml");
  writeFileAtomically(dir / "thesis.tex", "years of work");
  const std::string never =
      "--out " + dir.string() +
      ": exists and is not a spir log: refusing to replace it, even with --force";
  EXPECT_EQ(claim(dir, false), never);
  EXPECT_EQ(claim(dir, true), never);
  EXPECT_EQ(claim(dir / "thesis.tex", true),
            "--out " + (dir / "thesis.tex").string() +
                ": exists and is not a spir log: refusing to replace it, even with --force");
  fs::remove_all(dir);
}

TEST(Output, ReplaceOutputPutsTheNewFolderInPlaceAndRemovesTheEarlierOne) {
  const fs::path dir = test::scratchPath("replace_output");
  fs::remove_all(dir);
  fs::create_directories(dir / "log");
  writeFileAtomically(dir / "log" / "old.txt", "old");
  const fs::path fresh = temporaryBeside(dir / "log");
  fs::create_directories(fresh);
  writeFileAtomically(fresh / "new.txt", "new");
  replaceOutput(fresh, dir / "log");
  EXPECT_TRUE(fs::exists(dir / "log" / "new.txt"));
  EXPECT_FALSE(fs::exists(dir / "log" / "old.txt"));
  // Nothing else is left beside it: not the temporary, not the earlier log.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  // A temporary that is not there: the earlier output stays where it was.
  EXPECT_THROW(replaceOutput(dir / "missing", dir / "log"), std::runtime_error);
  EXPECT_TRUE(fs::exists(dir / "log" / "new.txt"));
  fs::remove_all(dir);
}

TEST(FileName, LowerExtensionLowersAsciiOnly) {
  EXPECT_EQ(lowerExtension("Robot.STL"), ".stl");
  EXPECT_EQ(lowerExtension("dir.d/mesh"), "");
  EXPECT_EQ(lowerExtension("a.tar.GZ"), ".gz");
}

TEST(Utf8, AByteOrderMarkIsSkippedAndNothingElse) {
  const auto after = [](const std::string& text) {
    std::istringstream in(text);
    skipByteOrderMark(in);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_EQ(after("\xEF\xBB\xBFsubject,condition"), "subject,condition");
  EXPECT_EQ(after("subject"), "subject");
  EXPECT_EQ(after("\xEF\xBBx"), "\xEF\xBBx");  // two bytes of a mark, then text
  EXPECT_EQ(after("\xEF"), "\xEF");
  EXPECT_EQ(after(""), "");
}

TEST(Utf8, AcceptsWellFormedTextAndRefusesTheRest) {
  EXPECT_TRUE(isWellFormedUtf8("plain ascii", false));
  EXPECT_TRUE(isWellFormedUtf8("\xC3\xA9t\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x9A\x97", false));
  EXPECT_FALSE(isWellFormedUtf8("\xC0\xAF", false));          // overlong '/'
  EXPECT_FALSE(isWellFormedUtf8("\xED\xA0\x80", false));      // a surrogate
  EXPECT_FALSE(isWellFormedUtf8("\xF4\x90\x80\x80", false));  // past U+10FFFF
  EXPECT_FALSE(isWellFormedUtf8("\xE2\x82", false));          // cut short
  EXPECT_FALSE(isWellFormedUtf8("tab\there", false));
  EXPECT_TRUE(isWellFormedUtf8("tab\there\r\n", true));
}

}  // namespace
}  // namespace spir
