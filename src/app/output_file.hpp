#pragma once
/// @file
/// Output files of the command line: checked before a long run starts (`check_writable`) and
/// written whole or not at all (`write_file`, or `TempFile` for a stream); they come from
/// armkit's one file wrapper.

#include "file.hpp"

namespace armkit::cli {

using detail::check_writable;
using detail::TempFile;
using detail::write_file;

}  // namespace armkit::cli
