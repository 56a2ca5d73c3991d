#include "panicle3d/core/process_memory.h"

#include <cstdlib>
#include <cstring>

#include <gtest/gtest.h>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace panicle3d {
namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kOwnAllocator = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(memory_sanitizer) || __has_feature(thread_sanitizer)
constexpr bool kOwnAllocator = true;
#else
constexpr bool kOwnAllocator = false;
#endif
#else
constexpr bool kOwnAllocator = false;
#endif

void* volatile sink = nullptr;  // keeps the compiler from eliding the malloc/free pair

TEST(ProcessMemory, FreedLargeBlocksStayInTheHeapForReuse) {
#if !defined(__GLIBC__)
  GTEST_SKIP() << "the policy is glibc's";
#else
  if (kOwnAllocator) GTEST_SKIP() << "a sanitizer replaces glibc's allocator";
  KeepFreedMemoryForReuse();
  constexpr std::size_t kBlock = 24u << 20;  // like one 6000x4000 8-bit mask, above glibc's default threshold
  const struct mallinfo2 before = mallinfo2();
  sink = std::malloc(kBlock);
  ASSERT_NE(sink, nullptr);
  std::memset(sink, 1, kBlock);
  const struct mallinfo2 held = mallinfo2();
  std::free(sink);
  const struct mallinfo2 after = mallinfo2();
  EXPECT_EQ(held.hblks, before.hblks) << "the block was served by its own mmap";
  EXPECT_GE(after.fordblks, kBlock) << "the freed block went back to the kernel";
#endif
}

}  // namespace
}  // namespace panicle3d
