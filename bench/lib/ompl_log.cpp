#include "armkit/bench/ompl_log.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <ostream>
#include <set>
#include <string_view>
#include <system_error>

#include "armkit/core/error.hpp"

namespace armkit::bench {
namespace {

[[noreturn]] void fail(const std::string& what) {
  throw InvalidArgument("write_ompl_log: " + what);
}

std::string quoted(std::string_view s) {
  return "'" + std::string(s) + "'";
}

bool has_any(std::string_view s, std::string_view chars) {
  return s.find_first_of(chars) != std::string_view::npos;
}

bool is_word(std::string_view s) {
  return !s.empty() && !has_any(s, " \t\r\n\v\f");
}

void require_word(std::string_view s, const std::string& what) {
  if (!is_word(s)) fail(what + " must be one word without whitespace, got " + quoted(s));
}

void require_line(std::string_view s, const std::string& what) {
  if (has_any(s, "\r\n")) fail(what + " must not contain a newline: " + quoted(s));
}

// Names end up as SQL column names after the parser joins their words: letters, digits, '_'
// and spaces (and `extra`), not starting with a digit, at least one non-space character.
void require_name(std::string_view s, const std::string& what, std::string_view extra = "") {
  if (has_any(s, ";")) fail(what + " must not contain ';': " + quoted(s));
  require_line(s, what);
  bool any = false;
  for (const char c : s) {
    const bool alpha = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
    const bool digit = c >= '0' && c <= '9';
    if (!alpha && !digit && c != ' ' && extra.find(c) == std::string_view::npos)
      fail(what + " may only hold letters, digits, '_' and spaces: " + quoted(s));
    if (digit && !any) fail(what + " must not start with a digit: " + quoted(s));
    any = any || c != ' ';
  }
  if (!any) fail(what + " must not be empty");
}

// The column name the parser derives from a run/progress property name.
std::string column_of(std::string_view name) {
  std::string out;
  bool gap = false;
  for (const char c : name) {
    if (c == ' ') {
      gap = !out.empty();
      continue;
    }
    if (gap) out += '_';
    gap = false;
    out += c;
  }
  return out;
}

// The column name the parser derives from an experiment parameter name.
std::string parameter_column_of(std::string_view name) {
  std::string out;
  for (const char c : name)
    if (c != ' ') out += c == '-' ? '_' : c;
  return out;
}

constexpr std::array<std::string_view, 5> kTypes = {"REAL", "INTEGER", "BOOLEAN", "ENUM", "STRING"};

void require_type(std::string_view type, const std::string& what) {
  for (const auto t : kTypes)
    if (type == t) return;
  fail(what + " has type " + quoted(type) + "; expected REAL, INTEGER, BOOLEAN, ENUM or STRING");
}

bool parses_integer(std::string_view s, long long& value) {
  const auto* end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(s.data(), end, value);
  return ec == std::errc() && ptr == end;
}

bool parses_finite_real(std::string_view s) {
  double value = 0.0;
  const auto* end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(s.data(), end, value);
  return ec == std::errc() && ptr == end && std::isfinite(value);
}

const OmplLogEnum* find_enum(const OmplLogExperiment& e, std::string_view column) {
  for (const auto& en : e.enums)
    if (column_of(en.name) == column) return &en;
  return nullptr;
}

// Checks one value against its column type; "" (missing) is always accepted.
// Progress values are also separated by ','.
void require_value(const OmplLogExperiment& e, const OmplLogColumn& col, std::string_view v,
                   bool progress, const std::string& what) {
  if (has_any(v, progress ? ";,\r\n" : ";\r\n"))
    fail(what + " must not contain " + (progress ? "';', ','" : "';'") +
         " or a newline: " + quoted(v));
  if (v.empty()) return;
  long long n = 0;
  const std::string bad = what + " is " + quoted(v) + ", not a valid " + col.type;
  if (col.type == "REAL") {
    if (v != "nan" && v != "inf" && !parses_finite_real(v)) fail(bad);
  } else if (col.type == "INTEGER") {
    if (!parses_integer(v, n)) fail(bad);
  } else if (col.type == "BOOLEAN") {
    if (v != "0" && v != "1") fail(bad + " (use 0 or 1)");
  } else if (col.type == "ENUM") {
    const OmplLogEnum* en = find_enum(e, column_of(col.name));
    if (!parses_integer(v, n) || n < 0 || en == nullptr ||
        n >= static_cast<long long>(en->values.size()))
      fail(bad + " (an index into enum " + quoted(column_of(col.name)) + ")");
  }
}

void require_columns(const OmplLogExperiment& e, const std::vector<OmplLogColumn>& cols,
                     const std::set<std::string>& reserved, const std::string& what) {
  std::set<std::string> seen;
  for (const auto& col : cols) {
    const std::string where = what + " " + quoted(col.name);
    require_name(col.name, where + " name");
    require_type(col.type, where);
    const std::string column = column_of(col.name);
    if (reserved.count(column) != 0) fail(where + " uses a name the parser reserves");
    if (!seen.insert(column).second) fail(where + " appears twice (as column " + column + ")");
    if (col.type == "ENUM" && find_enum(e, column) == nullptr)
      fail(where + " is an ENUM but no enum named " + quoted(column) + " is declared");
  }
}

void require_block(std::string_view text, const std::string& what) {
  std::size_t start = 0;
  while (start < text.size()) {
    if (text.substr(start, 4) == "|>>>") fail(what + " has a line starting with \"|>>>\"");
    const std::size_t nl = text.find('\n', start);
    if (nl == std::string_view::npos) break;
    start = nl + 1;
  }
}

void require_nonnegative(double v, const std::string& what) {
  if (!std::isfinite(v) || v < 0.0) fail(what + " must be finite and >= 0");
}

void validate(const OmplLogExperiment& e) {
  require_word(e.library, "library");
  require_word(e.version, "version");
  require_word(e.name, "experiment name");
  require_word(e.host, "host");
  require_line(e.date, "date");
  require_block(e.setup, "setup");
  require_block(e.cpu_info, "cpu_info");
  require_nonnegative(e.time_limit_s, "time_limit_s");
  require_nonnegative(e.memory_limit_mb, "memory_limit_mb");
  require_nonnegative(e.total_duration_s, "total_duration_s");
  if (e.run_count < 0) fail("run_count must be >= 0");

  const std::set<std::string> experiment_columns = {
      "id",      "name",     "totaltime", "timelimit", "memorylimit", "runcount",
      "version", "hostname", "cpuinfo",   "date",      "seed",        "setup"};
  std::set<std::string> seen;
  for (const auto& p : e.parameters) {
    const std::string where = "experiment parameter " + quoted(p.name);
    require_name(p.name, where + " name", "-");
    require_type(p.type, where);
    if (p.type == "ENUM") fail(where + " cannot be an ENUM");
    const std::string column = parameter_column_of(p.name);
    if (experiment_columns.count(column) != 0) fail(where + " uses a name the parser reserves");
    if (!seen.insert(column).second) fail(where + " appears twice");
    require_line(p.value, where + " value");
    if (p.value.find(" = ") != std::string::npos) fail(where + " value must not contain \" = \"");
    require_value(e, {p.name, p.type}, p.value, false, where + " value");
  }

  seen.clear();
  for (const auto& en : e.enums) {
    const std::string where = "enum " + quoted(en.name);
    require_name(en.name, where + " name");
    if (has_any(en.name, " ")) fail(where + " name must not contain spaces");
    if (!seen.insert(column_of(en.name)).second) fail(where + " is declared twice");
    for (const auto& v : en.values) {
      require_line(v, where + " value");
      if (has_any(v, "|")) fail(where + " value must not contain '|': " + quoted(v));
    }
  }

  if (e.planners.empty()) fail("the experiment has no planners");
  for (const auto& pl : e.planners) {
    const std::string where = "planner " + quoted(pl.name);
    if (pl.name.empty()) fail("a planner has an empty name");
    require_line(pl.name, "planner name");
    for (const auto& s : pl.common) {
      if (s.name.empty()) fail(where + " has a common property with an empty name");
      require_line(s.name, where + " common property name");
      require_line(s.value, where + " common property " + quoted(s.name));
    }
    require_columns(e, pl.run_properties, {"id", "experimentid", "plannerid"},
                    where + " run property");
    for (std::size_t r = 0; r < pl.runs.size(); ++r) {
      const auto& row = pl.runs[r];
      const std::string run = where + " run " + std::to_string(r);
      if (row.size() != pl.run_properties.size())
        fail(run + " has " + std::to_string(row.size()) + " values, expected " +
             std::to_string(pl.run_properties.size()) + " (one per run property)");
      for (std::size_t k = 0; k < row.size(); ++k)
        require_value(e, pl.run_properties[k], row[k], false,
                      run + " value of " + quoted(pl.run_properties[k].name));
    }

    const auto& pr = pl.progress;
    if (pr.properties.empty()) {
      if (!pr.runs.empty()) fail(where + " has progress data but no progress properties");
      continue;
    }
    require_columns(e, pr.properties, {"runid"}, where + " progress property");
    bool has_time = false;
    for (const auto& col : pr.properties)
      has_time = has_time || (column_of(col.name) == "time" && col.type == "REAL");
    if (!has_time) fail(where + " progress properties need a \"time\" column of type REAL");
    if (pr.runs.size() != pl.runs.size())
      fail(where + " has progress data for " + std::to_string(pr.runs.size()) + " runs, expected " +
           std::to_string(pl.runs.size()) + " (one per run)");
    for (std::size_t r = 0; r < pr.runs.size(); ++r) {
      for (std::size_t s = 0; s < pr.runs[r].size(); ++s) {
        const auto& sample = pr.runs[r][s];
        const std::string at =
            where + " progress run " + std::to_string(r) + " sample " + std::to_string(s);
        if (sample.size() != pr.properties.size())
          fail(at + " has " + std::to_string(sample.size()) + " values, expected " +
               std::to_string(pr.properties.size()) + " (one per progress property)");
        for (std::size_t k = 0; k < sample.size(); ++k)
          require_value(e, pr.properties[k], sample[k], true,
                        at + " value of " + quoted(pr.properties[k].name));
      }
    }
  }
}

// Shortest text that reads back as the same double.
std::string real(double v) {
  std::array<char, 64> buf{};
  const auto [ptr, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), ec == std::errc() ? ptr : buf.data());
}

void write_block(std::ostream& out, const std::string& text) {
  out << "<<<|\n" << text;
  if (!text.empty() && text.back() != '\n') out << '\n';
  out << "|>>>\n";
}

void write_columns(std::ostream& out, const std::vector<OmplLogColumn>& cols) {
  for (const auto& col : cols) out << col.name << ' ' << col.type << '\n';
}

}  // namespace

void write_ompl_log(std::ostream& out, const OmplLogExperiment& e) {
  validate(e);

  out << e.library << " version " << e.version << '\n';
  out << "Experiment " << e.name << '\n';
  out << e.parameters.size() << " experiment properties\n";
  for (const auto& p : e.parameters) out << p.name << ' ' << p.type << " = " << p.value << '\n';
  out << "Running on " << e.host << '\n';
  out << "Starting at " << e.date << '\n';
  write_block(out, e.setup);
  if (!e.cpu_info.empty()) write_block(out, e.cpu_info);
  out << e.seed << " is the random seed\n";
  out << real(e.time_limit_s) << " seconds per run\n";
  out << real(e.memory_limit_mb) << " MB per run\n";
  out << e.run_count << " runs per planner\n";
  out << real(e.total_duration_s) << " seconds spent to collect the data\n";
  out << e.enums.size() << " enum types\n";
  for (const auto& en : e.enums) {
    out << en.name;
    for (const auto& v : en.values) out << '|' << v;
    out << '\n';
  }

  out << e.planners.size() << " planners\n";
  for (const auto& pl : e.planners) {
    out << pl.name << '\n';
    out << pl.common.size() << " common properties\n";
    for (const auto& s : pl.common) out << s.name << " = " << s.value << '\n';
    out << pl.run_properties.size() << " properties for each run\n";
    write_columns(out, pl.run_properties);
    out << pl.runs.size() << " runs\n";
    for (const auto& row : pl.runs) {
      for (const auto& v : row) out << v << "; ";
      out << '\n';
    }
    if (!pl.progress.properties.empty()) {
      out << pl.progress.properties.size() << " progress properties for each run\n";
      write_columns(out, pl.progress.properties);
      out << pl.progress.runs.size() << " runs\n";
      for (const auto& run : pl.progress.runs) {
        for (const auto& sample : run) {
          for (const auto& v : sample) out << v << ',';
          out << ';';
        }
        out << '\n';
      }
    }
    out << ".\n";
  }
  out.flush();
  if (!out) throw FileError("write_ompl_log: writing to the output stream failed");
}

}  // namespace armkit::bench
