#include "lcgi/runtime/automethod.h"

#include <gtest/gtest.h>

#include <functional>
#include <string>

namespace lcgi {
namespace {

// Runs frames with the given times per method (frame index from 1, brute?) and returns the
// methods used, one letter per frame: b = brute force, l = Lightcuts.
std::string Frames(AutoMethod& a, int frames, const std::function<double(int, bool)>& time) {
  std::string used;
  for (int f = 1; f <= frames; ++f) {
    const bool brute = a.BeginFrame();
    EXPECT_EQ(brute, a.brute());
    used += brute ? 'b' : 'l';
    a.Report(time(f, brute));
  }
  return used;
}

TEST(AutoMethod, WithoutCalibrationEveryFrameUsesThePrior) {
  AutoMethod a(true, {.calibrate = false});
  EXPECT_EQ(Frames(a, 6, [](int, bool brute) { return brute ? 100.0 : 1.0; }), "bbbbbb");
  AutoMethod b(false, {.calibrate = false});
  EXPECT_EQ(Frames(b, 4, [](int, bool brute) { return brute ? 1.0 : 100.0; }), "llll");
}

TEST(AutoMethod, TimesTheOtherMethodOnceAndKeepsTheFaster) {
  AutoMethod a(true, {.probeInterval = 0});
  EXPECT_TRUE(a.brute());  // the prior before the first frame
  EXPECT_EQ(Frames(a, 6, [](int, bool brute) { return brute ? 10.0 : 5.0; }), "blllll");
  EXPECT_FALSE(a.keptBrute());
  EXPECT_EQ(a.time(true), 10.0);
  EXPECT_EQ(a.time(false), 5.0);
  AutoMethod b(true, {.probeInterval = 0});
  EXPECT_EQ(Frames(b, 6, [](int, bool brute) { return brute ? 5.0 : 10.0; }), "blbbbb");
  EXPECT_TRUE(b.keptBrute());
}

// Lightcuts' first frame with a term cache stores the terms: its time does not count.
TEST(AutoMethod, WarmUpFramesDoNotCount) {
  AutoMethod a(false, {.lightcutsWarmup = 1, .probeInterval = 0});
  const auto time = [](int f, bool brute) { return brute ? 30.0 : (f == 1 ? 100.0 : 20.0); };
  EXPECT_EQ(Frames(a, 5, time), "llbll");
  EXPECT_EQ(a.time(false), 20.0);
  EXPECT_FALSE(a.keptBrute());
  // From the brute force, Lightcuts runs its warm-up frame and one timed frame.
  AutoMethod b(true, {.lightcutsWarmup = 1, .probeInterval = 0});
  EXPECT_EQ(Frames(b, 6, [](int, bool brute) { return brute ? 30.0 : 20.0; }), "blllll");
  AutoMethod c(true, {.lightcutsWarmup = 1, .probeInterval = 0});
  EXPECT_EQ(Frames(c, 6, [](int, bool brute) { return brute ? 10.0 : 20.0; }), "bllbbb");
}

// The least of several timings of one frame counts (the same lighting computed again).
TEST(AutoMethod, TheLeastReportOfAFrameCounts) {
  AutoMethod a(true, {.probeInterval = 0});
  for (int f = 0; f < 3; ++f) {
    a.BeginFrame();
    a.Report(a.brute() ? 50.0 : 40.0);
    a.Report(a.brute() ? 8.0 : 30.0);
  }
  EXPECT_EQ(a.time(true), 8.0);
  EXPECT_EQ(a.time(false), 30.0);
  EXPECT_TRUE(a.keptBrute());
}

// Every probeInterval frames after a choice the other method is timed again: the choice
// follows a change of the costs, and one slow frame of the kept method does not switch.
TEST(AutoMethod, TimesTheOtherMethodAgainAfterTheInterval) {
  AutoMethod a(true, {.probeInterval = 4});
  // Frames 1-2 time both (Lightcuts slower); from frame 9 on Lightcuts is faster.
  const auto time = [](int f, bool brute) { return brute ? 10.0 : (f < 9 ? 12.0 : 5.0); };
  EXPECT_EQ(Frames(a, 14, time),
            "blbbbblbbb"
            "blll");
  EXPECT_FALSE(a.keptBrute());
  // A spike of the kept brute force just before the timing of Lightcuts (frame 6) is not its
  // time: the least of its last three is.
  AutoMethod b(true, {.probeInterval = 4});
  const auto spike = [](int f, bool brute) { return brute ? (f == 6 ? 50.0 : 10.0) : 12.0; };
  EXPECT_EQ(Frames(b, 8, spike), "blbbbblb");
  EXPECT_TRUE(b.keptBrute());
  EXPECT_EQ(b.time(true), 10.0);
}

}  // namespace
}  // namespace lcgi
