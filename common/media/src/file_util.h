// Internal: bounded whole-file reads and atomic writes used by the clip I/O.
#pragma once

#include "activelight/base/status.h"

#include <cstddef>
#include <string>
#include <string_view>

namespace activelight::media {

// The file's contents; an error naming the file when it is missing,
// unreadable or larger than maxBytes (checked before reading).
Expected<std::string> readBoundedFile(const std::string& path, std::size_t maxBytes);

// Writes to a temporary file beside `path`, then renames it over `path`, so a
// reader never sees half a file.
Status writeFileAtomically(const std::string& path, std::string_view contents);

}  // namespace activelight::media
