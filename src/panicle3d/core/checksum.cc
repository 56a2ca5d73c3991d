#include "panicle3d/core/checksum.h"

#include <fstream>
#include <memory>
#include <vector>

#include <openssl/evp.h>

#include "panicle3d/core/error.h"

namespace panicle3d {
namespace {

struct DigestContext {
  DigestContext() : context(EVP_MD_CTX_new(), EVP_MD_CTX_free) {
    if (!context || EVP_DigestInit_ex(context.get(), EVP_sha256(), nullptr) != 1) {
      ThrowInternalError("OpenSSL: cannot initialise SHA-256");
    }
  }
  void Update(const void* data, std::size_t size) {
    if (EVP_DigestUpdate(context.get(), data, size) != 1) ThrowInternalError("OpenSSL: SHA-256 update failed");
  }
  std::string HexDigest() {
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int length = 0;
    if (EVP_DigestFinal_ex(context.get(), digest, &length) != 1) ThrowInternalError("OpenSSL: SHA-256 final failed");
    static const char* kHex = "0123456789abcdef";
    std::string hex;
    for (unsigned int i = 0; i < length; ++i) {
      hex += kHex[digest[i] >> 4];
      hex += kHex[digest[i] & 15];
    }
    return hex;
  }
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> context;
};

}  // namespace

std::string Sha256OfFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) ThrowInputError("{}: cannot be read; check that it exists and is readable", path.string());
  DigestContext digest;
  std::vector<char> buffer(1 << 20);
  while (in) {
    in.read(buffer.data(), std::streamsize(buffer.size()));
    digest.Update(buffer.data(), std::size_t(in.gcount()));
  }
  if (in.bad()) ThrowInputError("{}: read error while checksumming it", path.string());
  return digest.HexDigest();
}

std::string Sha256OfBytes(std::string_view bytes) {
  DigestContext digest;
  digest.Update(bytes.data(), bytes.size());
  return digest.HexDigest();
}

}  // namespace panicle3d
