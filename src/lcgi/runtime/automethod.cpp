#include "lcgi/runtime/automethod.h"

#include <algorithm>

namespace lcgi {

AutoMethod::AutoMethod(bool bruteFirst, const Settings& settings)
    : s_(settings), kept_(bruteFirst ? 1 : 0), method_(kept_) {}

bool AutoMethod::BeginFrame() {
  // The frame that ends: its time counts once the method has run past its warm-up.
  if (frames_ > 0 && frameTime_ >= 0 && run_[method_] > Warmup(method_)) Count(method_, frameTime_);
  frameTime_ = -1;
  ++frames_;
  ++sinceChoice_;
  if (s_.calibrate) {
    const int other = 1 - kept_;
    if (probing_ && time_[other] >= 0) {  // the other method is timed: keep the faster
      probing_ = false;
      sinceChoice_ = 0;
      if (time_[other] < time_[kept_]) {
        kept_ = other;
        recent_[0] = time_[other];
        recent_[1] = recent_[2] = -1;
      }
    } else if (!probing_ && time_[kept_] >= 0 &&
               (probes_ == 0 || (s_.probeInterval > 0 && sinceChoice_ >= s_.probeInterval))) {
      probing_ = true;
      ++probes_;
      time_[other] = -1;
    }
  }
  method_ = probing_ ? 1 - kept_ : kept_;
  ++run_[method_];
  run_[1 - method_] = 0;
  return brute();
}

void AutoMethod::Report(double time) {
  frameTime_ = frameTime_ < 0 ? time : std::min(frameTime_, time);
}

void AutoMethod::Count(int method, double t) {
  if (method != kept_) {  // the other method's timing
    time_[method] = t;
    return;
  }
  recent_[2] = recent_[1];
  recent_[1] = recent_[0];
  recent_[0] = t;
  double least = t;
  for (const double r : recent_)
    if (r >= 0) least = std::min(least, r);
  time_[method] = least;
}

}  // namespace lcgi
