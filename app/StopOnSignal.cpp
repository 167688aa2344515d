#include "StopOnSignal.h"

namespace fv {
namespace {

std::atomic<bool> gStop{false};
extern "C" void onStopSignal(int) { gStop = true; }

}  // namespace

std::atomic<bool>& stopSignalled() { return gStop; }

StopOnSignal::StopOnSignal() {
  gStop = false;
  for (int k = 0; k < 3; ++k)
    if ((mOld[k] = std::signal(kSignals[k], onStopSignal)) == SIG_IGN) std::signal(kSignals[k], SIG_IGN);
}

StopOnSignal::~StopOnSignal() {
  for (int k = 0; k < 3; ++k) std::signal(kSignals[k], mOld[k]);
}

}  // namespace fv
