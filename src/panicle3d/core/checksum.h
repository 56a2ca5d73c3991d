#pragma once
// SHA-256 (OpenSSL) of files and strings, as lowercase hex: how report.json and batch manifests
// record what a run read, so that a batch sees when an input changed.
#include <filesystem>
#include <string>
#include <string_view>

namespace panicle3d {

// Throws InputError naming the file if it cannot be read.
std::string Sha256OfFile(const std::filesystem::path& path);
std::string Sha256OfBytes(std::string_view bytes);

}  // namespace panicle3d
