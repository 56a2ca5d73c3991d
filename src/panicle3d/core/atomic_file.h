#pragma once
// Every output of panicle3d is written to a temporary file next to its final name and
// then renamed over it, so an interrupted run (Ctrl-C, crash, full disk) never leaves a
// half-written PLY/YAML/PNG behind that a later stage or another tool would trust.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>

namespace panicle3d {

// Calls write(temp_path) with a fresh path "<name>.tmp-<pid>-<counter>" in the directory
// of `path`, then renames it onto `path`. If write throws (or the rename fails) the
// temporary file is removed and the exception propagates. Throws InputError if the
// directory does not exist or is not writable. The callback must create temp_path.
void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(const std::filesystem::path& temp_path)>& write);

// The checks WriteFileAtomically makes before writing, for commands that should fail
// before hours of work rather than after (train): `path` names a file (not a folder, device
// or pipe, which a rename would replace) in an existing writable folder, and its name
// leaves room for the temporary suffix. Throws InputError naming `path`.
void CheckWritableFile(const std::filesystem::path& path);

// The longest file name `dir`'s file system allows (255 when it does not say).
std::size_t MaxNameLength(const std::filesystem::path& dir);

// WriteFileAtomically with a callback that writes `bytes` verbatim.
void WriteBytesAtomically(const std::filesystem::path& path, std::string_view bytes);

// Creates `dir` (and its parents) if needed and proves it is writable by creating and
// removing a probe file. `option_name` (e.g. "`out`", an option in backquotes, which the CLI shows as its flag) starts
// the InputError message.
void EnsureWritableDirectory(const std::filesystem::path& dir, const std::string& option_name);

}  // namespace panicle3d
