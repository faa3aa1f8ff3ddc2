// Scratch folders of the tests, written once: a fresh empty folder for the running test under
// the system's temporary folder, removed when the test ends if it passed, kept (its path printed)
// when it failed, so that a run leaves nothing behind but what a failure needs looked at.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

namespace lcgi::test {

namespace detail {

// Removes the folders handed out during a test when it ends.
class ScratchCleaner : public ::testing::EmptyTestEventListener {
 public:
  std::vector<std::filesystem::path> folders;
  void OnTestEnd(const ::testing::TestInfo& info) override {
    for (const auto& dir : folders) {
      if (info.result()->Failed()) {
        std::printf("kept the scratch folder of the failed test: %s\n", dir.string().c_str());
      } else {
        std::error_code ignored;
        std::filesystem::remove_all(dir, ignored);
      }
    }
    folders.clear();
  }
};

inline ScratchCleaner& Cleaner() {
  static ScratchCleaner* cleaner = [] {
    auto* c = new ScratchCleaner;  // owned by gtest's listener list
    ::testing::UnitTest::GetInstance()->listeners().Append(c);
    return c;
  }();
  return *cleaner;
}

}  // namespace detail

/// A fresh empty folder for the running test: <temp>/<prefix><suite>_<test>_<pid> (the pid: ctest
/// runs tests as concurrent processes, and other build folders may run the same tests at the
/// same time). Removed when the test ends, unless it failed.
inline std::filesystem::path ScratchFolder(const std::string& prefix = "lcgi_") {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = prefix + info->test_suite_name() + "_" + info->name();
  for (char& c : name)
    if (c == '/') c = '_';  // parameterised tests' names
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  detail::Cleaner().folders.push_back(dir);
  return dir;
}

}  // namespace lcgi::test
