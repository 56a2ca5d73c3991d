#pragma once
// SHA-256 (OpenSSL) of files and strings, as lowercase hex: how a batch recognises that a
// plant's inputs or parameters changed since its outputs were written.
#include <filesystem>
#include <string>
#include <string_view>

namespace panicle3d::batch {

// Throws InputError naming the file if it cannot be read.
std::string Sha256OfFile(const std::filesystem::path& path);
std::string Sha256OfBytes(std::string_view bytes);

}  // namespace panicle3d::batch
