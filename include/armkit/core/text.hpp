#pragma once
/// @file
/// Small text helpers shared by the layers that write text formats.

#include <string>
#include <string_view>

namespace armkit {

/// `text` made safe inside XML character data and quoted attribute values: & < > " ' become
/// entity references; control characters other than tab and newline, which XML 1.0 forbids even
/// as character references, are dropped.
std::string xml_escape(std::string_view text);

}  // namespace armkit
