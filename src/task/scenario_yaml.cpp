// A scenario's YAML syntax, checked line by line before yaml-cpp parses it: yaml-cpp reports an
// unclosed bracket on the line after it and in its own terms.

#include "scenario_yaml.hpp"

#include <vector>

#include "armkit/core/error.hpp"

namespace armkit::task_detail {

namespace {

struct Line {
  int number = 0;  // 1-based
  std::string text;
  int indent = 0;
  bool content = false;  // neither blank nor a comment
};

std::vector<Line> lines_of(const std::string& text) {
  std::vector<Line> out;
  size_t start = 0;
  int n = 1;
  while (start <= text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    Line l;
    l.number = n++;
    l.text = text.substr(start, end - start);
    if (!l.text.empty() && l.text.back() == '\r') l.text.pop_back();
    const size_t first = l.text.find_first_not_of(' ');
    l.indent = first == std::string::npos ? 0 : static_cast<int>(first);
    l.content = first != std::string::npos && l.text[first] != '#' && l.text[first] != '\t';
    out.push_back(l);
    if (end == text.size()) break;
    start = end + 1;
  }
  return out;
}

struct Open {
  char c;
  int line, column, line_indent;
};

char closer(char open) {
  return open == '[' ? ']' : '}';
}

/// Brackets and quotes, line by line; throws at the first that does not close where it should.
void check_brackets(const std::vector<Line>& lines, const std::string& file) {
  std::vector<Open> stack;
  auto unclosed = [&](const Open& o) {
    throw ParseError({file, o.line, o.column}, std::string("this '") + o.c +
                                                   "' is not closed (expected a '" + closer(o.c) +
                                                   "' before the next entry)");
  };
  for (size_t li = 0; li < lines.size(); ++li) {
    const Line& l = lines[li];
    const std::string& t = l.text;
    const size_t tab = t.find_first_not_of(' ');
    if (tab != std::string::npos && t[tab] == '\t')
      throw ParseError({file, l.number, static_cast<int>(tab) + 1},
                       "a tab in the indentation; YAML indents with spaces");
    if (!l.content) continue;
    // A flow collection left open on an earlier line continues only on lines indented deeper.
    if (!stack.empty() && l.indent <= stack.front().line_indent) unclosed(stack.back());
    for (size_t i = 0; i < t.size(); ++i) {
      const char c = t[i];
      const bool token_start = i == 0 || t[i - 1] == ' ' || t[i - 1] == '[' || t[i - 1] == '{' ||
                               t[i - 1] == ',' || t[i - 1] == ':';
      if (c == '#' && (i == 0 || t[i - 1] == ' ')) break;
      if ((c == '"' || c == '\'') && token_start) {
        size_t k = i + 1;
        for (; k < t.size(); ++k) {
          if (c == '"' && t[k] == '\\') {
            ++k;
            continue;
          }
          if (t[k] == c) {
            if (c == '\'' && k + 1 < t.size() && t[k + 1] == '\'') {
              ++k;
              continue;
            }
            break;
          }
        }
        if (k >= t.size())
          throw ParseError({file, l.number, static_cast<int>(i) + 1},
                           std::string("this string is not closed on its line (expected a ") + c +
                               " before the line ends)");
        i = k;
        continue;
      }
      if (c == '[' || c == '{') {
        stack.push_back({c, l.number, static_cast<int>(i) + 1, l.indent});
      } else if (c == ']' || c == '}') {
        if (stack.empty())
          throw ParseError(
              {file, l.number, static_cast<int>(i) + 1},
              std::string("a '") + c + "' with no '" + (c == ']' ? '[' : '{') + "' before it");
        if (closer(stack.back().c) != c)
          throw ParseError({file, l.number, static_cast<int>(i) + 1},
                           std::string("this '") + c + "' closes the '" + stack.back().c +
                               "' at column " + std::to_string(stack.back().column) +
                               ", which needs a '" + closer(stack.back().c) + "' first");
        stack.pop_back();
      }
    }
  }
  if (!stack.empty()) unclosed(stack.back());
}

/// The content line before line `number`, or null.
const Line* previous_content(const std::vector<Line>& lines, int number) {
  for (int i = number - 2; i >= 0; --i)
    if (lines[static_cast<size_t>(i)].content) return &lines[static_cast<size_t>(i)];
  return nullptr;
}

}  // namespace

YAML::Node load_scenario_yaml(const std::string& text, const std::string& file) {
  const std::vector<Line> lines = lines_of(text);
  check_brackets(lines, file);
  try {
    return detail::yaml::load_text(text, file);
  } catch (const ParseError& e) {
    const std::string& d = e.detail();
    const SourceLocation& w = e.where();
    if (d.find("illegal map value") != std::string::npos) {
      // "key" on its own line, then an indented block: yaml-cpp notices on the next line.
      const Line* prev = previous_content(lines, w.line);
      if (prev && prev->text.find(':') == std::string::npos &&
          prev->text.find("- ") == std::string::npos)
        throw ParseError({file, prev->number, prev->indent + 1},
                         "expected 'key: value'; this line has no ':'");
      throw ParseError(w, "a ':' where a value was expected; quote a value that holds ': '");
    }
    if (d.find("end of map not found") != std::string::npos ||
        d.find("end of sequence not found") != std::string::npos)
      throw ParseError(w, "this line's indentation does not match the entries above it");
    if (d.find("illegal block entry") != std::string::npos)
      throw ParseError(w, "a '- ' list entry where none belongs (check this line's indentation)");
    throw;
  }
}

}  // namespace armkit::task_detail
