#include "../../support/TestUtil.h"

#include <fv/core/AtomicFile.h>
#include <fv/core/Error.h>
#include <fv/core/TempFile.h>

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstring>

TEST(AtomicFile, NothingAppearsUntilCommit) {
  fv::test::ScratchDir dir;
  const auto path = dir / "out.bin";
  {
    fv::AtomicFile f(path);
    f.write("hello", 5);
    EXPECT_FALSE(std::filesystem::exists(path));
    f.commit();
  }
  EXPECT_EQ(fv::test::readFile(path), "hello");
}

// A link at the output (a screenshot named through one) has its target written, a
// dangling link's too, and the link stays: it used to be replaced by a file.
TEST(AtomicFile, ALinkHasItsTargetWrittenAndStays) {
  fv::test::ScratchDir dir;
  std::filesystem::create_directories(dir / "real");
  fv::test::writeFile(dir / "real" / "a.png", "old");
  std::filesystem::create_symlink("real/a.png", dir / "link.png");            // relative to the link's directory
  std::filesystem::create_symlink(dir / "link.png", dir / "link2.png");       // a link to a link
  std::filesystem::create_symlink(dir / "real" / "b.png", dir / "dangling.png");
  for (const char* name : {"link.png", "link2.png", "dangling.png"}) {
    fv::AtomicFile f(dir / name);
    f.write(name, std::strlen(name));
    f.commit();
  }
  EXPECT_TRUE(std::filesystem::is_symlink(dir / "link.png"));
  EXPECT_TRUE(std::filesystem::is_symlink(dir / "link2.png"));
  EXPECT_TRUE(std::filesystem::is_symlink(dir / "dangling.png"));
  EXPECT_EQ(fv::test::readFile(dir / "real" / "a.png"), "link2.png");
  EXPECT_EQ(fv::test::readFile(dir / "real" / "b.png"), "dangling.png");
  // A loop of links is an error naming the path given; no link of it is replaced.
  std::filesystem::create_symlink("loop-b", dir / "loop-a");
  std::filesystem::create_symlink("loop-a", dir / "loop-b");
  try {
    fv::AtomicFile f(dir / "loop-a");
    FAIL();
  } catch (const fv::Error& e) {
    EXPECT_NE(std::string(e.what()).find("loop-a: cannot create: too many levels of symbolic links"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(std::filesystem::is_symlink(dir / "loop-a"));
  EXPECT_TRUE(std::filesystem::is_symlink(dir / "loop-b"));
}

TEST(AtomicFile, AbandonedWriteKeepsTheOldFileAndLeavesNoTemporary) {
  fv::test::ScratchDir dir;
  const auto path = dir / "out.bin";
  fv::test::writeFile(path, "old");
  {
    fv::AtomicFile f(path);
    f.write("new contents", 12);
  }  // destroyed without commit, as on an exception
  EXPECT_EQ(fv::test::readFile(path), "old");
  int entries = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path())) ++entries;
  EXPECT_EQ(entries, 1);
}

// A process killed while writing cannot run the destructor: the file being written
// has no name until commit(), so nothing is left (fv-gen's OBJ left a 205 MB
// "big.obj.tmp-PID" when killed). Where the file system has no O_TMPFILE it is the
// named temporary, as before; this machine kind's file systems have it.
TEST(AtomicFile, WhileWritingNothingIsInTheDirectory) {
  fv::test::ScratchDir dir;
  if (const int fd = ::open(dir.path().c_str(), O_TMPFILE | O_WRONLY, 0600); fd >= 0 && ::access("/proc/self/fd", X_OK) == 0) {
    ::close(fd);
  } else {
    if (fd >= 0) ::close(fd);
    GTEST_SKIP() << "no O_TMPFILE or no /proc here: the named temporary is used";
  }
  const auto path = dir / "out.bin";
  const auto entries = [&] {
    int n = 0;
    for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path())) ++n;
    return n;
  };
  fv::AtomicFile f(path);
  f.write(std::string(10u << 20, 'x').data(), 10u << 20);
  f.writeAt(0, "head", 4);
  EXPECT_EQ(entries(), 0);
  f.commit();
  EXPECT_EQ(entries(), 1);
  EXPECT_EQ(fv::test::readFile(path).substr(0, 5), "headx");
  EXPECT_EQ(std::filesystem::file_size(path), 10u << 20);
}

// What only naming the file can find wrong fails at once, not after the work: a
// name one byte too long for the temporary's suffix, under the umask's mode.
TEST(AtomicFile, ANameTooLongFailsBeforeAnythingIsWritten) {
  fv::test::ScratchDir dir;
  const std::string name(250, 'r');  // + ".tmp-PID" is over NAME_MAX (255)
  EXPECT_THROW(fv::AtomicFile(dir / name), fv::Error);
  const mode_t old = ::umask(077);
  {
    fv::AtomicFile f(dir / "private");
    f.write("x", 1);
    f.commit();
  }
  ::umask(old);
  struct stat st {};
  ASSERT_EQ(::stat((dir / "private").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
}

TEST(AtomicFile, WriteAtPatchesAHeader) {
  fv::test::ScratchDir dir;
  fv::AtomicFile f(dir / "x");
  f.write("0000abcd", 8);
  f.writeAt(0, "1234", 4);
  f.write("ef", 2);
  f.commit();
  EXPECT_EQ(fv::test::readFile(dir / "x"), "1234abcdef");
}

TEST(AtomicFile, UnwritableDirectoryIsAnError) {
  EXPECT_THROW(fv::AtomicFile("/nonexistent-dir/x"), fv::Error);
}

TEST(TempFile, ReadsBackWhatWasAppended) {
  fv::TempFile t;
  std::string expect;
  for (int i = 0; i < 100000; ++i) {
    const std::string s = std::to_string(i);
    t.append(s.data(), s.size());
    expect += s;
  }
  t.flush();
  std::string got(expect.size(), '\0');
  t.read(0, got.data(), got.size());
  EXPECT_EQ(got, expect);
  EXPECT_THROW(t.read(expect.size(), got.data(), 1), fv::Error);
}
