#pragma once
// Private helper for reading XML with file:line diagnostics.

#include <tinyxml2.h>

#include <string>

#include "armkit/core/error.hpp"

namespace armkit::xml {

/// Parses `xml` into `doc`. @throws ParseError at tinyxml2's line for malformed XML.
inline void parse(tinyxml2::XMLDocument& doc, const std::string& xml, const std::string& file) {
  if (doc.Parse(xml.c_str(), xml.size()) == tinyxml2::XML_SUCCESS) return;
  std::string msg = doc.ErrorStr() ? doc.ErrorStr() : "malformed XML";
  // tinyxml2 prefixes "Error=... ErrorID=... (0x..) Line number=N: "; keep the readable part.
  if (auto p = msg.find(": "); p != std::string::npos && msg.rfind("Error=", 0) == 0)
    msg = msg.substr(p + 2);
  throw ParseError({file, doc.ErrorLineNum()}, "malformed XML: " + msg);
}

}  // namespace armkit::xml
