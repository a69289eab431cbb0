#include "sceneflow/io/atomic_file.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstring>

#include <filesystem>

#include "io_test_support.hpp"

namespace sceneflow::io {
namespace {

namespace fs = std::filesystem;

std::size_t entries_in(const std::string& dir) {
  return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

TEST(AtomicFile, WritesTheBytesAndLeavesNoTemporary) {
  testing::TempDir dir;
  const std::vector<std::uint8_t> bytes = {1, 2, 3, 0, 255};
  write_file_atomically(dir.file("a.bin"), bytes);
  EXPECT_EQ(testing::read_bytes(dir.file("a.bin")), bytes);
  EXPECT_EQ(entries_in(dir.path()), 1u);
}

TEST(AtomicFile, ReplacesAnExistingFile) {
  testing::TempDir dir;
  testing::write_text(dir.file("a.bin"), "old content that is longer");
  write_file_atomically(dir.file("a.bin"), {9});
  EXPECT_EQ(testing::read_bytes(dir.file("a.bin")), std::vector<std::uint8_t>{9});
}

TEST(AtomicFile, WritesAnEmptyFile) {
  testing::TempDir dir;
  write_file_atomically(dir.file("e"), {});
  EXPECT_TRUE(fs::exists(dir.file("e")));
  EXPECT_EQ(fs::file_size(dir.file("e")), 0u);
}

TEST(AtomicFile, ReportsAMissingFolderAndLeavesNothing) {
  testing::TempDir dir;
  const std::string path = dir.file("no/such/folder/a.bin");
  EXPECT_FILE_ERROR(write_file_atomically(path, {1}), path, "cannot create temporary file");
  EXPECT_EQ(entries_in(dir.path()), 0u);
}

TEST(AtomicFile, RenameOntoAFolderFailsAndRemovesTheTemporary) {
  testing::TempDir dir;
  fs::create_directories(dir.file("target/inner"));
  EXPECT_FILE_ERROR(write_file_atomically(dir.file("target"), {1}), dir.file("target"), "cannot rename");
  EXPECT_FALSE(fs::exists(dir.file("target.tmp." + std::to_string(::getpid()))));
}

TEST(AtomicFile, ReadsAWholeFile) {
  testing::TempDir dir;
  std::vector<std::uint8_t> bytes(300000);
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<std::uint8_t>(i * 7);
  testing::write_bytes(dir.file("big"), bytes);
  EXPECT_EQ(read_file_bytes(dir.file("big")), bytes);
}

TEST(AtomicFile, ReadReportsMissingFileAndDirectory) {
  testing::TempDir dir;
  EXPECT_FILE_ERROR(read_file_bytes(dir.file("x")), dir.file("x"), "no such file");
  EXPECT_FILE_ERROR(read_file_bytes(dir.path()), dir.path(), "is a directory");
}

TEST(AtomicFile, ReadReportsAPathThatCannotBeOpened) {
  // A bound unix socket exists but cannot be opened as a file, even by root.
  testing::TempDir dir;
  const std::string path = dir.file("sock");
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  ASSERT_LT(path.size(), sizeof(address.sun_path));
  std::strncpy(address.sun_path, path.c_str(), sizeof(address.sun_path) - 1);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)), 0);
  EXPECT_FILE_ERROR(read_file_bytes(path), path, "cannot open");
  ::close(fd);
}

}  // namespace
}  // namespace sceneflow::io
