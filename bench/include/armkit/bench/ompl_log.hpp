#pragma once
/// @file
/// A writer for OMPL's plain-text benchmark log (the `.log` files that
/// `ompl_benchmark_statistics.py` turns into the SQLite database Planner Arena shows). armkit
/// writes these files itself instead of running `ompl::tools::Benchmark`.
///
/// Layout written (one item per line; `<...>` are values):
///
///     <library> version <version>
///     Experiment <name>
///     <P> experiment properties
///     <name> <TYPE> = <value>                      (P lines)
///     Running on <host>
///     Starting at <date>
///     <<<|
///     <setup text, any number of lines>
///     |>>>
///     <<<|  <cpu info>  |>>>                       (only when cpu_info is not empty)
///     <seed> is the random seed
///     <time limit> seconds per run
///     <memory limit> MB per run
///     <run count> runs per planner
///     <total duration> seconds spent to collect the data
///     <E> enum types
///     <enum name>|<value 0>|<value 1>|...          (E lines)
///     <N> planners
///     then per planner:
///     <planner name>
///     <C> common properties
///     <name> = <value>                             (C lines)
///     <K> properties for each run
///     <name> <TYPE>                                (K lines)
///     <R> runs
///     <v1>; <v2>; ...; <vK>;                       (R lines, "; " after every value)
///     [<Q> progress properties for each run, Q "<name> <TYPE>" lines, "<R> runs", then R lines
///      of samples "<v1>,...,<vQ>,;" back to back]
///     .

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

namespace armkit::bench {

/// A named value without a type: a planner setting ("range = 0.5").
struct OmplLogSetting {
  std::string name;   ///< setting name; no newline, not empty
  std::string value;  ///< setting value; no newline
};

/// A typed column: a per-run or progress property ("solution length", "REAL").
struct OmplLogColumn {
  /// Property name: letters, digits, '_' and spaces, not starting with a digit. The parser turns
  /// spaces into '_' and uses the result as an SQL column name.
  std::string name;
  /// One of "REAL", "INTEGER", "BOOLEAN", "ENUM", "STRING".
  std::string type;
};

/// A typed experiment-wide parameter ("robot STRING = mega6"), stored by the parser as an extra
/// column of its `experiments` table.
struct OmplLogParameter {
  std::string name;   ///< like OmplLogColumn::name, '-' allowed too (the parser maps it to '_')
  std::string type;   ///< "REAL", "INTEGER", "BOOLEAN" or "STRING"
  std::string value;  ///< checked against `type`; no newline, no " = "
};

/// An enumeration: ENUM run properties store an index into `values`. The parser matches an enum
/// to a property by name (property name with spaces replaced by '_').
struct OmplLogEnum {
  std::string name;                 ///< e.g. "status"; same rules as OmplLogColumn::name
  std::vector<std::string> values;  ///< descriptions, index = stored value; no '|' or newline
};

/// Optional time series recorded during each run (OMPL's "planner progress properties").
struct OmplLogProgress {
  /// Columns of each sample; empty means the planner has no progress section. When not empty it
  /// must contain a "time" column of type REAL (the parser's progress table is keyed on it).
  std::vector<OmplLogColumn> properties;
  /// runs[r][s][p]: run r (same order and count as OmplLogPlanner::runs), sample s, value of
  /// property p. Values follow the rules of OmplLogPlanner::runs and contain no ','.
  std::vector<std::vector<std::vector<std::string>>> runs;
};

/// One planner (configuration) of the experiment.
struct OmplLogPlanner {
  /// Planner name, e.g. "geometric_RRTConnect" (OMPL prefixes "geometric_"/"control_", which
  /// plots strip); no newline, not empty.
  std::string name;
  /// Settings shared by all runs, written as "name = value".
  std::vector<OmplLogSetting> common;
  /// The per-run columns, in the order of the values of each row of `runs`.
  std::vector<OmplLogColumn> run_properties;
  /// One row per run, one value per entry of `run_properties`; "" = missing (the parser stores
  /// NULL). Values contain no ';' or newline and must parse as their column's type: REAL a finite
  /// number, or "nan"/"inf" (stored as NULL); INTEGER an integer; BOOLEAN "0" or "1"; ENUM an
  /// index into the enum of the same name; STRING any text.
  std::vector<std::vector<std::string>> runs;
  /// Optional per-run time series.
  OmplLogProgress progress;
};

/// A whole benchmark experiment: one `.log` file.
struct OmplLogExperiment {
  /// First token of the first line. The parser takes token 1 == "version" as the marker of this
  /// line and stores "<library> <version>"; one word, no whitespace.
  std::string library = "armkit";
  std::string version;        ///< e.g. "0.1.0"; one word (the parser keeps only the last token)
  std::string name;           ///< experiment name; one word (the parser keeps only the last token)
  std::string host;           ///< host name; one word (the parser keeps only the last token)
  std::string date;           ///< start time, e.g. "2025-01-31T12:00:00"; no newline
  std::string setup;          ///< free text describing the problem; no line may start with "|>>>"
  std::string cpu_info;       ///< free text; the block is left out when empty
  std::uint64_t seed = 0;     ///< random seed
  double time_limit_s = 0.0;  ///< time limit of each run, seconds; finite, >= 0
  double memory_limit_mb = 0.0;   ///< memory limit of each run, MB; finite, >= 0
  int run_count = 0;              ///< runs requested per planner; >= 0
  double total_duration_s = 0.0;  ///< wall time of the whole experiment, seconds; finite, >= 0
  std::vector<OmplLogParameter> parameters;  ///< experiment parameters (may be empty)
  std::vector<OmplLogEnum> enums;            ///< enums used by ENUM columns (may be empty)
  std::vector<OmplLogPlanner> planners;      ///< at least one
};

/// Writes `experiment` to `out` in OMPL's benchmark log format. Everything is validated before
/// the first byte is written: throws armkit::InvalidArgument when a row has the wrong number of
/// values, a name holds ';', a newline or other characters the parser cannot take, a type is
/// unknown, a value does not match its type, and so on (the message says which). Throws
/// armkit::FileError if the stream fails.
void write_ompl_log(std::ostream& out, const OmplLogExperiment& experiment);

}  // namespace armkit::bench
