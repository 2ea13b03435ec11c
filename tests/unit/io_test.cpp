// armkit_io, the one wrapper of yaml-cpp and nlohmann-json: parse errors carry file:line(:column),
// typed getters say where and what, and a written file is replaced whole or not at all.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include "file.hpp"
#include "json.hpp"
#include "test_support.hpp"
#include "yaml.hpp"

namespace armkit {
namespace {

using test::message_of;

namespace fs = std::filesystem;

// A fresh folder of this test's own under the system's temporary folder.
fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("armkit_io_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string contents(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Json, SyntaxErrorsNameTheFileAndLine) {
  const std::string text = "{\n  \"a\": 1,\n  \"b\": ,\n}\n";
  try {
    (void)detail::parse_json(text, "plan.json");
    FAIL() << "expected ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.where().file, "plan.json");
    EXPECT_EQ(e.where().line, 3);
    EXPECT_EQ(std::string(e.what()).rfind("plan.json:3: ", 0), 0u) << e.what();
  }
  EXPECT_EQ(detail::parse_json("{\"a\": [1, 2]}", "ok.json")["a"][1].get<int>(), 2);
}

TEST(Json, ReadingAMissingFileIsAFileError) {
  const fs::path missing = scratch("json_missing") / "none.json";
  EXPECT_EQ(message_of<FileError>([&] { (void)detail::read_json_file(missing); }),
            missing.string() + ": cannot open file");
}

TEST(Yaml, SyntaxErrorsNameTheFileLineAndColumn) {
  try {
    (void)detail::yaml::load_text("a: 1\nb: [1, 2\nc: 3\n", "s.yaml");
    FAIL() << "expected ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.where().file, "s.yaml");
    EXPECT_GE(e.where().line, 2);
    EXPECT_GT(e.where().column, 0);
    EXPECT_NE(std::string(e.what()).find(": invalid YAML: "), std::string::npos) << e.what();
  }
}

TEST(Yaml, TypedGettersSayWhereAndWhat) {
  const auto root = detail::yaml::load_text("x: abc\nv: [1, 2]\nflag: maybe\nn: .nan\n", "f.yaml");
  EXPECT_EQ(message_of<ParseError>([&] { (void)detail::yaml::number("f.yaml", root["x"], "x"); }),
            "f.yaml:1:4: x: expected a number, found 'abc'");
  EXPECT_EQ(message_of<ParseError>([&] { (void)detail::yaml::vec3("f.yaml", root["v"], "v"); }),
            "f.yaml:2:4: v: expected a list of 3 numbers");
  EXPECT_EQ(
      message_of<ParseError>([&] { (void)detail::yaml::boolean("f.yaml", root["flag"], "flag"); }),
      "f.yaml:3:7: flag: expected true or false");
  EXPECT_EQ(message_of<ParseError>([&] { (void)detail::yaml::number("f.yaml", root["n"], "n"); }),
            "f.yaml:4:4: n: expected a finite number, found '.nan'");
  EXPECT_EQ(message_of<ParseError>([&] {
              detail::yaml::check_keys("f.yaml", root, "root", {"x", "v", "flag"});
            }),
            "f.yaml:4:1: root: unknown key 'n' (expected one of: flag, v, x)");
  EXPECT_EQ(message_of<ParseError>(
                [&] { (void)detail::yaml::required_number("f.yaml", root, "y", "root"); }),
            "f.yaml:1:1: root: missing field 'y'");
}

TEST(Yaml, LoadFileReadsAndNamesTheFile) {
  const fs::path dir = scratch("yaml_file");
  std::ofstream(dir / "a.yaml") << "k: [\n";
  EXPECT_EQ(message_of<ParseError>([&] {
              (void)detail::yaml::load_file(dir / "a.yaml");
            }).rfind((dir / "a.yaml").string() + ":", 0),
            0u);
  EXPECT_EQ(message_of<FileError>([&] { (void)detail::yaml::load_file(dir / "none.yaml"); }),
            (dir / "none.yaml").string() + ": cannot open file");
}

TEST(WriteFile, ReplacesTheFileWholeAndLeavesNoTemporary) {
  const fs::path dir = scratch("write");
  const fs::path out = dir / "out.json";
  detail::write_file(out, "first\n");
  EXPECT_EQ(contents(out), "first\n");
  fs::permissions(out, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  detail::write_file(out, "second, longer than the first\n");
  EXPECT_EQ(contents(out), "second, longer than the first\n");
  // The replacement keeps the permissions of the file it replaces.
  EXPECT_EQ(fs::status(out).permissions(),
            fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) entries += e.path() == out ? 1 : 100;
  EXPECT_EQ(entries, 1) << "a temporary file was left beside the output";
}

TEST(WriteFile, ASymbolicLinksTargetIsReplacedNotTheLink) {
  const fs::path dir = scratch("symlink");
  detail::write_file(dir / "real.txt", "old");
  fs::create_symlink(dir / "real.txt", dir / "link.txt");
  detail::write_file(dir / "link.txt", "new");
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir / "link.txt")));
  EXPECT_EQ(contents(dir / "real.txt"), "new");
}

TEST(WriteFile, FailuresNameThePathAndTheReason) {
  const fs::path dir = scratch("fail");
  EXPECT_EQ(message_of<FileError>([&] { detail::write_file(dir, "x"); }),
            dir.string() + ": cannot write (it is a directory)");
  const fs::path nowhere = dir / "no_such_dir" / "out.txt";
  EXPECT_EQ(message_of<FileError>([&] { detail::write_file(nowhere, "x"); }),
            nowhere.string() + ": cannot write (No such file or directory)");
  EXPECT_FALSE(fs::exists(dir / "no_such_dir"));
  // A device is written in place: its own error is the reason.
  if (fs::exists("/dev/full")) {
    EXPECT_EQ(message_of<FileError>([] { detail::write_file("/dev/full", "x"); }),
              "/dev/full: cannot write (No space left on device)");
  }
  if (fs::exists("/dev/null")) {
    EXPECT_NO_THROW(detail::write_file("/dev/null", "x"));
    EXPECT_FALSE(fs::is_regular_file("/dev/null"));
  }
}

// A streamed file: the old file stays until commit(), which replaces it whole (a second name of
// the old file, a hard link, keeps the old text); uncommitted, nothing is left but the old file.
TEST(TempFile, ReplacesTheFileOnCommitOnly) {
  const fs::path dir = scratch("tempfile");
  const fs::path out = dir / "log.csv", other = dir / "old.csv";
  detail::write_file(out, "old\n");
  fs::create_hard_link(out, other);
  {
    detail::TempFile f(out);
    f.stream() << "new, not committed\n";
  }
  EXPECT_EQ(contents(out), "old\n");
  auto entries = [&] {
    return std::distance(fs::directory_iterator(dir), fs::directory_iterator());
  };
  EXPECT_EQ(entries(), 2) << "an uncommitted temporary was left";
  {
    detail::TempFile f(out);
    f.stream() << "t,q\n";
    EXPECT_EQ(contents(out), "old\n") << "written in place before commit()";
    f.stream() << "0,1\n";
    f.commit();
  }
  EXPECT_EQ(contents(out), "t,q\n0,1\n");
  EXPECT_EQ(contents(other), "old\n");
  EXPECT_EQ(entries(), 2);

  const fs::path nowhere = dir / "no_such_dir" / "log.csv";
  EXPECT_EQ(message_of<FileError>([&] { detail::TempFile f(nowhere); }),
            nowhere.string() + ": cannot write (No such file or directory)");
  if (fs::exists("/dev/full")) {
    const std::string m = message_of<FileError>([] {
      detail::TempFile f("/dev/full");
      f.stream() << std::string(1 << 16, 'x');
      f.commit();
    });
    EXPECT_EQ(m.rfind("/dev/full: cannot write (", 0), 0u) << m;
  }
}

TEST(CheckWritable, NamesWhatIsInTheWay) {
  const fs::path dir = scratch("check");
  EXPECT_NO_THROW(detail::check_writable(""));
  EXPECT_NO_THROW(detail::check_writable((dir / "new.txt").string()));
  EXPECT_EQ(message_of<FileError>([&] { detail::check_writable(dir.string()); }),
            dir.string() + ": cannot write (it is a directory)");
  const std::string nowhere = (dir / "missing" / "x.txt").string();
  EXPECT_EQ(message_of<FileError>([&] { detail::check_writable(nowhere); }),
            nowhere + ": cannot write (no directory " + (dir / "missing").string() + ")");
}

}  // namespace
}  // namespace armkit
