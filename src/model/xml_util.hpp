#pragma once
// Private helper for reading XML with file:line diagnostics.

#include <tinyxml2.h>

#include <algorithm>
#include <cctype>
#include <string>

#include "armkit/core/error.hpp"

namespace armkit::xml {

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
  if (doc.Parse(xml.c_str(), xml.size()) == tinyxml2::XML_SUCCESS) return;
  // tinyxml2's ErrorStr() is "Error=<name> ErrorID=<n> (0x..) Line number=<n>[: <detail>]"; the
  // detail (an element's name) is kept, the codes are put in words.
  std::string detail = doc.ErrorStr() ? doc.ErrorStr() : "";
  const auto colon = detail.find(": ");
  detail = colon == std::string::npos ? std::string() : detail.substr(colon + 2);
  if (const std::string element = "XMLElement name="; detail.rfind(element, 0) == 0)
    detail = "in <" + detail.substr(element.size()) + ">";
  std::string what;
  switch (doc.ErrorID()) {
    case tinyxml2::XML_ERROR_EMPTY_DOCUMENT:
      what = "no XML element in the file";
      break;
    case tinyxml2::XML_ERROR_PARSING_TEXT:
      what = "text that is not XML (outside any element, or not a text file)";
      break;
    case tinyxml2::XML_ERROR_PARSING_ELEMENT:
      what = "an element that is not closed or not well formed";
      break;
    case tinyxml2::XML_ERROR_PARSING_ATTRIBUTE:
      what = "an attribute that is not well formed (name=\"value\")";
      break;
    case tinyxml2::XML_ERROR_MISMATCHED_ELEMENT:
      what = "a closing tag that does not match the open element";
      break;
    case tinyxml2::XML_ERROR_PARSING_COMMENT:
      what = "a comment that is not closed (-->)";
      break;
    case tinyxml2::XML_ERROR_PARSING_DECLARATION:
      what = "a declaration that is not well formed (<?xml ... ?>)";
      break;
    case tinyxml2::XML_ERROR_PARSING_CDATA:
      what = "a CDATA section that is not closed";
      break;
    default:
      what = "not well formed";
      break;
  }
  throw ParseError({file, doc.ErrorLineNum()},
                   "malformed XML: " + what + (detail.empty() ? "" : " (" + detail + ")"));
}

}  // namespace armkit::xml
