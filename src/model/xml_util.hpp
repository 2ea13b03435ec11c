#pragma once
// Private helper for reading XML with file:line diagnostics.

#include <tinyxml2.h>

#include <algorithm>
#include <cctype>
#include <string>
#include <utility>

#include "armkit/core/error.hpp"

namespace armkit::xml {

/// At most this many attributes in one element: tinyxml2 (and urdfdom's reader after it) checks
/// each new attribute against the element's others, so their cost grows with the square of the
/// count (100,000 took over 20 s). Robot files have a handful.
inline constexpr int kMaxAttributes = 1000;

/// @throws ParseError at the element's line when one has more than kMaxAttributes attributes.
/// Counts the '=' outside quotes in each start tag, in one pass over the text.
inline void check_attribute_counts(const std::string& xml, const std::string& file) {
  int line = 1, tag_line = 0, count = 0;
  bool in_tag = false;
  char quote = 0;
  for (std::size_t i = 0; i < xml.size(); ++i) {
    const char c = xml[i];
    if (c == '\n') ++line;
    if (!in_tag) {
      if (c == '<' && i + 1 < xml.size() && xml[i + 1] != '!' && xml[i + 1] != '?') {
        in_tag = true;
        tag_line = line;
        count = 0;
      }
    } else if (quote) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '=') {
      if (++count > kMaxAttributes)
        throw ParseError({file, tag_line}, "an element with more than " +
                                               std::to_string(kMaxAttributes) + " attributes");
    } else if (c == '>') {
      in_tag = false;
    }
  }
}

/// Parses `xml` into `doc`. @throws ParseError at the line of the fault for an empty file, a
/// binary one, or malformed XML, in words rather than tinyxml2's error codes.
inline void parse(tinyxml2::XMLDocument& doc, const std::string& xml, const std::string& file) {
  if (std::all_of(xml.begin(), xml.end(),
                  [](char ch) { return std::isspace(static_cast<unsigned char>(ch)); }))
    throw ParseError({file, 0}, "the file is empty (expected an XML document)");
  if (const auto nul = xml.find('\0'); nul != std::string::npos) {
    const int line =
        1 + static_cast<int>(std::count(xml.begin(), xml.begin() + static_cast<long>(nul), '\n'));
    throw ParseError({file, line}, "binary data (a NUL byte): not an XML text file");
  }
  check_attribute_counts(xml, file);
  if (doc.Parse(xml.c_str(), xml.size()) == tinyxml2::XML_SUCCESS) return;
  // tinyxml2's ErrorStr() is "Error=<name> ErrorID=<n> (0x..) Line number=<n>[: <detail>]"; the
  // detail (an element's name) is kept, the codes are put in words.
  std::string detail = doc.ErrorStr() ? doc.ErrorStr() : "";
  const auto colon = detail.find(": ");
  detail = colon == std::string::npos ? std::string() : detail.substr(colon + 2);
  if (const std::string element = "XMLElement name="; detail.rfind(element, 0) == 0)
    detail = "in <" + detail.substr(element.size()) + ">";
  // tinyxml2's codes in words; any other code is "not well formed".
  static constexpr std::pair<tinyxml2::XMLError, const char*> kWords[] = {
      {tinyxml2::XML_ERROR_EMPTY_DOCUMENT, "no XML element in the file"},
      {tinyxml2::XML_ERROR_PARSING_TEXT,
       "text that is not XML (outside any element, or not a text file)"},
      {tinyxml2::XML_ERROR_PARSING_ELEMENT, "an element that is not closed or not well formed"},
      {tinyxml2::XML_ERROR_PARSING_ATTRIBUTE,
       "an attribute that is not well formed (name=\"value\")"},
      {tinyxml2::XML_ERROR_MISMATCHED_ELEMENT,
       "a closing tag that does not match the open element"},
      {tinyxml2::XML_ERROR_PARSING_COMMENT, "a comment that is not closed (-->)"},
      {tinyxml2::XML_ERROR_PARSING_DECLARATION,
       "a declaration that is not well formed (<?xml ... ?>)"},
      {tinyxml2::XML_ERROR_PARSING_CDATA, "a CDATA section that is not closed"},
  };
  std::string what = "not well formed";
  for (const auto& [code, words] : kWords)
    if (doc.ErrorID() == code) what = words;
  throw ParseError({file, doc.ErrorLineNum()},
                   "malformed XML: " + what + (detail.empty() ? "" : " (" + detail + ")"));
}

}  // namespace armkit::xml
