// Makes assimp's OBJ importer fast to fuzz under AddressSanitizer, without changing what runs.
//
// ObjFileImporter::InternReadFile builds an IOStreamBuffer<char> for every file, whose
// constructor allocates a 16 MiB std::vector<char> (4096 x 4096 bytes), zeroes it and fills it
// with '\n', whatever the size of the file. ASan serves an allocation that large straight from
// mmap and gives it back to the system when it leaves the quarantine (and the pages of its
// shadow with it), so every OBJ input paid for about 5000 fresh page faults, which on this
// project's virtual machine cost tens of milliseconds: the mesh target ran 17 inputs/s.
//
// This file replaces the global operator new / operator delete of the fuzz target (linked with
// the shared ASan runtime, -shared-libasan, so that ASan's own operators can be replaced and are
// still called, through dlsym(RTLD_NEXT), for everything else). Exactly one 16 MiB block, the
// IOStreamBuffer's, is served from one resident region kept for the whole process; ASan's
// poisoning marks it unaddressable while it is not lent and guards a 4 KiB redzone after it, so
// reads and writes outside it or after it is freed are still reported (as use-after-poison). Its
// initial contents differ (the previous buffer's bytes, where ASan gives fresh pages), which
// std::vector's value-initialisation hides; every other allocation is ASan's, unchanged.
#include <dlfcn.h>
#include <sanitizer/asan_interface.h>
#include <sys/mman.h>

#include <atomic>
#include <cstddef>
#include <new>

namespace {

constexpr size_t kBlockBytes = size_t{4096} * 4096;  // assimp's IOStreamBuffer cache
constexpr size_t kRedzoneBytes = 4096;

std::atomic<bool> lent{false};

char* Pool() {  // mapped and faulted in on first use; nullptr if that failed
  static char* const pool = [] {
    void* p = mmap(nullptr, kBlockBytes + kRedzoneBytes, PROT_READ | PROT_WRITE,
                   MAP_PRIVATE | MAP_ANONYMOUS | MAP_POPULATE, -1, 0);
    if (p == MAP_FAILED) return static_cast<char*>(nullptr);
    ASAN_POISON_MEMORY_REGION(p, kBlockBytes + kRedzoneBytes);
    return static_cast<char*>(p);
  }();
  return pool;
}

template <typename F>
F Next(const char* name) {
  void* f = dlsym(RTLD_NEXT, name);
  if (!f) __builtin_trap();
  return reinterpret_cast<F>(f);
}

bool GiveBack(void* p) {
  if (!p || p != Pool()) return false;
  ASAN_POISON_MEMORY_REGION(p, kBlockBytes);
  lent = false;
  return true;
}

}  // namespace

void* operator new(size_t n) {
  if (n == kBlockBytes && Pool() && !lent.exchange(true)) {
    ASAN_UNPOISON_MEMORY_REGION(Pool(), kBlockBytes);
    return Pool();
  }
  static void* (*const asanNew)(size_t) = Next<void* (*)(size_t)>("_Znwm");
  return asanNew(n);
}

void operator delete(void* p) noexcept {
  if (GiveBack(p)) return;
  static void (*const asanDelete)(void*) = Next<void (*)(void*)>("_ZdlPv");
  asanDelete(p);
}

void operator delete(void* p, size_t n) noexcept {
  if (GiveBack(p)) return;
  static void (*const asanDelete)(void*, size_t) = Next<void (*)(void*, size_t)>("_ZdlPvm");
  asanDelete(p, n);
}
