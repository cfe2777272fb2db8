// Bounded whole-file reads and atomic writes.
#include "file_util.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <system_error>

namespace activelight::media {

Expected<std::string> readBoundedFile(const std::string& path, std::size_t maxBytes)
{
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
        return Status::error(path + ": file not found");
    }
    if (!std::filesystem::is_regular_file(path, ec)) {
        return Status::error(path + ": not a regular file");
    }
    const auto size = std::filesystem::file_size(path, ec);
    if (ec) {
        return Status::error(path + ": cannot read size: " + ec.message());
    }
    if (size > maxBytes) {
        return Status::error(path + ": file is " + std::to_string(size) + " bytes, more than the " +
                             std::to_string(maxBytes) + " allowed");
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return Status::error(path + ": cannot open: " + std::strerror(errno));
    }
    // Reads no more than the size checked above, even if the file grew since.
    std::string text(static_cast<std::size_t>(size), '\0');
    in.read(text.data(), static_cast<std::streamsize>(text.size()));
    text.resize(static_cast<std::size_t>(in.gcount()));
    if (in.bad()) {
        return Status::error(path + ": read error");
    }
    return text;
}

Status writeFileAtomically(const std::string& path, std::string_view contents)
{
    const std::string temporary = path + ".tmp";
    {
        std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
        if (!out) {
            return Status::error(path + ": cannot create: " + std::strerror(errno));
        }
        out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
        out.flush();
        if (!out) {
            return Status::error(path + ": write failed: " + std::strerror(errno));
        }
    }
    std::error_code ec;
    std::filesystem::rename(temporary, path, ec);
    if (ec) {
        std::filesystem::remove(temporary, ec);
        return Status::error(path + ": cannot replace: " + ec.message());
    }
    return Status::ok();
}

}  // namespace activelight::media
