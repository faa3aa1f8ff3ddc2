#include "lcgi/util/error.h"

#include <gtest/gtest.h>

#include <string>

namespace lcgi {
namespace {

TEST(Error, ShownKeepsMessagesOnOneShortLine) {
  EXPECT_EQ(Shown("fov_y_dg"), "fov_y_dg");
  EXPECT_EQ(Shown(std::string("a\nb\0c\x7f\xff", 7)), "a\\x0ab\\x00c\\x7f\\xff");
  const std::string shown = Shown(std::string(100000, 'k'));
  EXPECT_EQ(shown, std::string(80, 'k') + "...");
  EXPECT_EQ(Shown("abcdef", 3), "abc...");
  EXPECT_EQ(Shown("abc", 3), "abc");
}

}  // namespace
}  // namespace lcgi
