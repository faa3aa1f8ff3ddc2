#include "lcgi/util/files.h"

#include <gtest/gtest.h>

#include <set>

namespace lcgi {
namespace {

TEST(Files, LowerCaseExtensionKeepsTheDotAndOnlyTheLastExtension) {
  EXPECT_EQ(LowerCaseExtension("scene.OBJ"), ".obj");
  EXPECT_EQ(LowerCaseExtension("/a.b/Mesh.Ply"), ".ply");
  EXPECT_EQ(LowerCaseExtension("frames/out.tar.GZ"), ".gz");
  EXPECT_EQ(LowerCaseExtension("noextension"), "");
  EXPECT_EQ(LowerCaseExtension("dir.d/noextension"), "");
  EXPECT_EQ(LowerCaseExtension(".hidden"), "");
}

TEST(Files, TemporaryPathsAreBesideThePathAndNeverRepeat) {
  const std::string prefix = "/some/folder/image.png.tmp." + std::to_string(::getpid()) + ".";
  std::set<std::string> seen;
  for (int i = 0; i < 100; ++i) {
    const std::string t = TemporaryPath("/some/folder/image.png");
    EXPECT_TRUE(t.starts_with(prefix)) << t;
    EXPECT_EQ(std::filesystem::path(t).parent_path(), "/some/folder");
    EXPECT_TRUE(seen.insert(t).second) << t;
  }
}

}  // namespace
}  // namespace lcgi
