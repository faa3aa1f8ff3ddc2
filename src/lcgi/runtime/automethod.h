// --bound auto across frames: which of the brute force and Lightcuts each frame uses, chosen by
// timing both on this machine (the faster one depends on the CPU as much as on the VPL count:
// on Zen 1 Lightcuts with stored terms beat the brute force at 300 VPLs, on Zen 3 the brute
// force was as fast at 6.5k).
#pragma once

#include <cstdint>

namespace lcgi {

/// The choice of GiMethod::kAuto over a sequence of frames. The first frames use the prior
/// (the VPL-count threshold); then the other method runs for a frame (after `warmup` frames of
/// it whose time does not count: Lightcuts' first frame with a term cache stores the terms and
/// is slower than the later ones) and the one with the smaller time is kept. The kept method's
/// time is the least of its last three frames (a slow frame alone does not switch); every
/// probeInterval frames after a choice the other method is timed again, since the cuts change
/// with the lights.
class AutoMethod {
 public:
  struct Settings {
    bool calibrate = true;         ///< false: every frame uses the prior
    uint32_t bruteWarmup = 0;      ///< frames of the brute force before its time counts
    uint32_t lightcutsWarmup = 0;  ///< frames of Lightcuts before its time counts
    uint32_t probeInterval = 64;   ///< frames between timings of the other method (0: never)
  };

  AutoMethod() = default;
  AutoMethod(bool bruteFirst, const Settings& settings);

  /// Starts the next frame; returns whether it uses the brute force.
  bool BeginFrame();
  /// The time the current frame's method took (any unit; CPU time is meant). Called more than
  /// once in a frame (the same lighting computed again), the least counts.
  void Report(double time);

  /// The current frame's method (the prior before the first frame).
  [[nodiscard]] bool brute() const { return method_ == 1; }
  /// The method kept outside the timings of the other one.
  [[nodiscard]] bool keptBrute() const { return kept_ == 1; }
  /// The time last counted for a method, negative when it has not been timed.
  [[nodiscard]] double time(bool brute) const { return time_[brute ? 1 : 0]; }
  /// Frames begun so far.
  [[nodiscard]] uint64_t frames() const { return frames_; }

 private:
  void Count(int method, double t);
  [[nodiscard]] uint32_t Warmup(int method) const {
    return method == 1 ? s_.bruteWarmup : s_.lightcutsWarmup;
  }

  Settings s_;
  int kept_ = 0;    // 1 = brute force, 0 = Lightcuts
  int method_ = 0;  // the current frame's
  bool probing_ = false;
  uint32_t probes_ = 0;  // timings of the other method started
  uint64_t frames_ = 0;
  uint64_t sinceChoice_ = 0;         // frames since the last choice
  uint32_t run_[2] = {0, 0};         // consecutive frames each method has run up to now
  double time_[2] = {-1, -1};        // last counted time per method
  double recent_[3] = {-1, -1, -1};  // the kept method's last counted times
  double frameTime_ = -1;            // the current frame's least reported time
};

}  // namespace lcgi
