#pragma once
// Ctrl-C, a TERM or a HUP (the terminal closed) as a request to stop at the next
// frame, not as the end of the process: a headless run still writes the stats of the
// frames it rendered, and the window closes as if Esc had been pressed.

#include <atomic>
#include <csignal>

namespace fv {

// Set by the signals while a StopOnSignal is alive; cleared when one starts.
std::atomic<bool>& stopSignalled();

class StopOnSignal {
 public:
  // A signal the process was started ignoring stays ignored: `nohup` ignores HUP
  // (a background job in a script, INT), and such a run must go on.
  StopOnSignal();
  ~StopOnSignal();
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;

 private:
  static constexpr int kSignals[3] = {SIGINT, SIGTERM, SIGHUP};
  void (*mOld[3])(int) = {SIG_DFL, SIG_DFL, SIG_DFL};
};

}  // namespace fv
