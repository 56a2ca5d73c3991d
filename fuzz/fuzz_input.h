#pragma once
// The libFuzzer side of the targets. The readers take a path, so each input is written
// to one scratch file per process (on /dev/shm when there is one, to keep the disk out of
// the loop). InputError with a one-line message is the expected end of malformed input;
// any other exception escapes LLVMFuzzerTestOneInput, and libFuzzer reports the abort
// from std::terminate as a crash.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

#include "fuzz_readers.h"

namespace panicle3d::fuzz {

[[noreturn]] inline void Fail(const std::string& what) {
  std::fprintf(stderr, "fuzz: %s\n", what.c_str());
  std::abort();
}

class ScratchFile {
 public:
  explicit ScratchFile(const char* extension) {
    std::error_code ec;
    const std::filesystem::path shm("/dev/shm");
    const std::filesystem::path dir =
        std::filesystem::is_directory(shm, ec) ? shm : std::filesystem::temp_directory_path();
    path_ = dir / ("panicle3d-fuzz-" + std::to_string(::getpid()) + extension);
  }
  // libFuzzer ends a time-limited run with exit(), which runs this; a crash leaves the
  // (small) file behind.
  ~ScratchFile() {
    std::error_code ignored;
    std::filesystem::remove(path_, ignored);
  }
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;

  const std::filesystem::path& Write(const std::uint8_t* data, std::size_t size) const {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    out.close();
    if (!out) Fail("cannot write the scratch file " + path_.string());
    return path_;
  }

 private:
  std::filesystem::path path_;
};

template <typename Read>
void Run(Read&& read, const std::filesystem::path& path) {
  try {
    read(path);
  } catch (const InputError& e) {
    if (!IsOneLine(e.what())) Fail(std::string("InputError message is not one line: [") + e.what() + "]");
  }
}

}  // namespace panicle3d::fuzz
