// Tests of the OMPL benchmark-log writer: exact text, missing values, every validation error,
// and (when python3 was found) a read-back with a stdlib re-implementation of OMPL's log reader.

#include "armkit/bench/ompl_log.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "armkit/core/error.hpp"

namespace armkit::bench {
namespace {

// Two planners, two runs each; the second run of RRTConnect failed (no solution length) and
// PRM records progress samples.
OmplLogExperiment tiny() {
  OmplLogExperiment e;
  e.version = "0.1.0";
  e.name = "mega6_shelf";
  e.host = "bench01";
  e.date = "2025-01-31T12:00:00";
  e.setup = "robot mega6\nscene shelf";
  e.seed = 42;
  e.time_limit_s = 5.0;
  e.memory_limit_mb = 4096.0;
  e.run_count = 2;
  e.total_duration_s = 3.25;
  e.parameters = {{"robot", "STRING", "mega6"}, {"goal-count", "INTEGER", "1"}};
  e.enums = {{"status", {"unknown", "exact solution", "timeout"}}};

  OmplLogPlanner rrt;
  rrt.name = "geometric_RRTConnect";
  rrt.common = {{"range", "0.5"}};
  rrt.run_properties = {{"time", "REAL"},
                        {"solved", "BOOLEAN"},
                        {"status", "ENUM"},
                        {"solution length", "REAL"},
                        {"solution segments", "INTEGER"}};
  rrt.runs = {{"0.125", "1", "1", "2.5", "7"}, {"5.001", "0", "2", "", ""}};

  OmplLogPlanner prm;
  prm.name = "geometric_PRM";
  prm.run_properties = {{"time", "REAL"}, {"solved", "BOOLEAN"}};
  prm.runs = {{"0.5", "1"}, {"0.75", "1"}};
  prm.progress.properties = {{"best cost", "REAL"}, {"time", "REAL"}};
  prm.progress.runs = {{{"nan", "0.1"}, {"3.5", "0.2"}}, {{"4", "0.1"}}};

  e.planners = {rrt, prm};
  return e;
}

const char* const kTinyLog =
    "armkit version 0.1.0\n"
    "Experiment mega6_shelf\n"
    "2 experiment properties\n"
    "robot STRING = mega6\n"
    "goal-count INTEGER = 1\n"
    "Running on bench01\n"
    "Starting at 2025-01-31T12:00:00\n"
    "<<<|\n"
    "robot mega6\n"
    "scene shelf\n"
    "|>>>\n"
    "42 is the random seed\n"
    "5 seconds per run\n"
    "4096 MB per run\n"
    "2 runs per planner\n"
    "3.25 seconds spent to collect the data\n"
    "1 enum types\n"
    "status|unknown|exact solution|timeout\n"
    "2 planners\n"
    "geometric_RRTConnect\n"
    "1 common properties\n"
    "range = 0.5\n"
    "5 properties for each run\n"
    "time REAL\n"
    "solved BOOLEAN\n"
    "status ENUM\n"
    "solution length REAL\n"
    "solution segments INTEGER\n"
    "2 runs\n"
    "0.125; 1; 1; 2.5; 7; \n"
    "5.001; 0; 2; ; ; \n"
    ".\n"
    "geometric_PRM\n"
    "0 common properties\n"
    "2 properties for each run\n"
    "time REAL\n"
    "solved BOOLEAN\n"
    "2 runs\n"
    "0.5; 1; \n"
    "0.75; 1; \n"
    "2 progress properties for each run\n"
    "best cost REAL\n"
    "time REAL\n"
    "2 runs\n"
    "nan,0.1,;3.5,0.2,;\n"
    "4,0.1,;\n"
    ".\n";

std::string write(const OmplLogExperiment& e) {
  std::ostringstream out;
  write_ompl_log(out, e);
  return out.str();
}

TEST(OmplLog, TinyExperimentExactText) {
  EXPECT_EQ(write(tiny()), kTinyLog);
}

TEST(OmplLog, CpuInfoBlockOnlyWhenGiven) {
  auto e = tiny();
  e.setup.clear();
  e.cpu_info = "model name: test cpu\n";
  const std::string text = write(e);
  EXPECT_NE(text.find("Starting at 2025-01-31T12:00:00\n<<<|\n|>>>\n<<<|\nmodel name: test cpu\n"
                      "|>>>\n42 is the random seed\n"),
            std::string::npos)
      << text;
}

TEST(OmplLog, MissingValuesAreEmptyFields) {
  auto e = tiny();
  e.planners[0].runs = {{"", "", "", "", ""}, {"1", "", "", "", "3"}};
  const std::string text = write(e);
  EXPECT_NE(text.find("2 runs\n; ; ; ; ; \n1; ; ; ; 3; \n.\n"), std::string::npos) << text;
}

TEST(OmplLog, NoRunPropertiesAndNoRuns) {
  auto e = tiny();
  e.parameters.clear();
  e.enums.clear();
  e.planners.resize(1);
  e.planners[0].run_properties.clear();
  e.planners[0].runs.clear();
  const std::string text = write(e);
  EXPECT_NE(text.find("0 experiment properties\nRunning on"), std::string::npos) << text;
  EXPECT_NE(text.find("0 enum types\n1 planners\n"), std::string::npos) << text;
  EXPECT_NE(text.find("0 properties for each run\n0 runs\n.\n"), std::string::npos) << text;
}

// Expects write_ompl_log to throw InvalidArgument whose message contains `needle`.
void expect_invalid(const OmplLogExperiment& e, const std::string& needle) {
  std::ostringstream out;
  try {
    write_ompl_log(out, e);
    ADD_FAILURE() << "no exception; expected one mentioning \"" << needle << "\"";
  } catch (const InvalidArgument& err) {
    EXPECT_NE(std::string(err.what()).find(needle), std::string::npos) << err.what();
  }
  EXPECT_TRUE(out.str().empty()) << "nothing may be written before validation passes";
}

TEST(OmplLog, RejectsRowWithWrongValueCount) {
  auto e = tiny();
  e.planners[0].runs[1].pop_back();
  expect_invalid(e, "run 1 has 4 values, expected 5");
  e = tiny();
  e.planners[1].progress.runs[0][1].push_back("1");
  expect_invalid(e, "sample 1 has 3 values, expected 2");
}

TEST(OmplLog, RejectsSemicolonOrNewlineInPropertyName) {
  auto e = tiny();
  e.planners[0].run_properties[3].name = "solution;length";
  expect_invalid(e, "must not contain ';'");
  e = tiny();
  e.planners[0].run_properties[3].name = "solution\nlength";
  expect_invalid(e, "must not contain a newline");
  e = tiny();
  e.planners[1].progress.properties[0].name = "best;cost";
  expect_invalid(e, "must not contain ';'");
}

TEST(OmplLog, RejectsNamesTheParserCannotUseAsColumns) {
  auto e = tiny();
  e.planners[0].run_properties[3].name = "length(m)";
  expect_invalid(e, "may only hold letters");
  e = tiny();
  e.planners[0].run_properties[3].name = "2nd length";
  expect_invalid(e, "must not start with a digit");
  e = tiny();
  e.planners[0].run_properties[3].name = "  ";
  expect_invalid(e, "must not be empty");
  e = tiny();
  e.planners[0].run_properties[3].name = "solution_segments";  // same column as "solution segments"
  expect_invalid(e, "appears twice");
  e = tiny();
  e.planners[0].run_properties[3].name = "plannerid";
  expect_invalid(e, "reserves");
  e = tiny();
  e.parameters[0].name = "seed";
  expect_invalid(e, "reserves");
}

TEST(OmplLog, RejectsUnknownTypes) {
  auto e = tiny();
  e.planners[0].run_properties[0].type = "DOUBLE";
  expect_invalid(e, "type 'DOUBLE'");
  e = tiny();
  e.planners[0].run_properties[0].type = "real";
  expect_invalid(e, "type 'real'");
  e = tiny();
  e.parameters[0].type = "ENUM";
  expect_invalid(e, "cannot be an ENUM");
}

TEST(OmplLog, RejectsValuesThatDoNotMatchTheirType) {
  auto e = tiny();
  e.planners[0].runs[0][0] = "fast";
  expect_invalid(e, "not a valid REAL");
  e.planners[0].runs[0][0] = "-inf";
  expect_invalid(e, "not a valid REAL");
  e = tiny();
  e.planners[0].runs[0][1] = "true";
  expect_invalid(e, "use 0 or 1");
  e = tiny();
  e.planners[0].runs[0][2] = "3";  // status has 3 values: 0..2
  expect_invalid(e, "index into enum 'status'");
  e = tiny();
  e.planners[0].runs[0][4] = "7.5";
  expect_invalid(e, "not a valid INTEGER");
  e = tiny();
  e.planners[0].run_properties[4].type = "STRING";
  e.planners[0].runs[0][4] = "a; b";
  expect_invalid(e, "must not contain ';'");
  e = tiny();
  e.planners[1].progress.runs[0][0][0] = "1,5";
  expect_invalid(e, "must not contain ';', ','");
  e = tiny();
  e.parameters[1].value = "one";
  expect_invalid(e, "not a valid INTEGER");
}

TEST(OmplLog, RejectsEnumProblems) {
  auto e = tiny();
  e.enums.clear();
  expect_invalid(e, "no enum named 'status'");
  e = tiny();
  e.enums[0].values[1] = "exact|solution";
  expect_invalid(e, "must not contain '|'");
  e = tiny();
  e.enums.push_back(e.enums[0]);
  expect_invalid(e, "declared twice");
}

TEST(OmplLog, RejectsBadProgressSections) {
  auto e = tiny();
  e.planners[1].progress.properties[1].name = "clock";
  expect_invalid(e, "\"time\" column of type REAL");
  e = tiny();
  e.planners[1].progress.runs.pop_back();
  expect_invalid(e, "progress data for 1 runs, expected 2");
  e = tiny();
  e.planners[1].progress.properties.clear();
  expect_invalid(e, "progress data but no progress properties");
}

TEST(OmplLog, RejectsBadHeaderFields) {
  auto e = tiny();
  e.name = "mega6 shelf";
  expect_invalid(e, "experiment name must be one word");
  e = tiny();
  e.host.clear();
  expect_invalid(e, "host must be one word");
  e = tiny();
  e.version = "0.1.0 beta";
  expect_invalid(e, "version must be one word");
  e = tiny();
  e.date = "today\n";
  expect_invalid(e, "date must not contain a newline");
  e = tiny();
  e.setup = "a\n|>>> b\n";
  expect_invalid(e, "setup has a line starting with \"|>>>\"");
  e = tiny();
  e.time_limit_s = -1.0;
  expect_invalid(e, "time_limit_s must be finite");
  e = tiny();
  e.run_count = -1;
  expect_invalid(e, "run_count must be >= 0");
  e = tiny();
  e.planners.clear();
  expect_invalid(e, "no planners");
  e = tiny();
  e.planners[0].name = "a\nb";
  expect_invalid(e, "planner name must not contain a newline");
  e = tiny();
  e.planners[0].common[0].value = "1\n2";
  expect_invalid(e, "common property 'range' must not contain a newline");
  e = tiny();
  e.parameters[0].value = "a = b";
  expect_invalid(e, "must not contain \" = \"");
}

// Reads the log back with tests/tools/read_ompl_log.py (a stdlib re-implementation of OMPL's
// reader that loads the data into SQLite).
TEST(OmplLog, ReadsBackWithPythonReader) {
  const std::string python = ARMKIT_TEST_PYTHON;
  if (python.empty()) GTEST_SKIP() << "skipped: python3 not found";
  const auto path = std::filesystem::temp_directory_path() / "armkit_ompl_log_test.log";
  {
    std::ofstream f(path);
    write_ompl_log(f, tiny());
  }
  const std::string script = std::string(ARMKIT_TEST_SOURCE_DIR) + "/tests/tools/read_ompl_log.py";
  const std::string cmd = "\"" + python + "\" \"" + script + "\" \"" + path.string() + "\" 2>&1";
  std::string output;
  FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  char buf[512];
  while (fgets(buf, sizeof buf, pipe) != nullptr) output += buf;
  const int rc = pclose(pipe);
  std::filesystem::remove(path);
  EXPECT_EQ(rc, 0) << output;
  EXPECT_EQ(output,
            "version=armkit 0.1.0 experiment=mega6_shelf host=bench01 planners=2 runs=4 "
            "samples=3 enums=3 params=2 null_lengths=1\n");
}

}  // namespace
}  // namespace armkit::bench
