#include "ProgressLine.h"

#include <unistd.h>

#include <cstdio>

namespace fv {
namespace {
bool gOpen = false;  // a line redrawn in place, not yet ended
}  // namespace

bool progressRedraws() { return ::isatty(STDERR_FILENO) == 1; }

void showProgressLine(const std::string& text) {
  if (progressRedraws()) {
    std::fprintf(stderr, "\r%s", text.c_str());
    std::fflush(stderr);
    gOpen = true;
  } else {  // without the padding that blanks a longer line before it on a terminal
    std::fprintf(stderr, "%s\n", text.substr(0, text.find_last_not_of(' ') + 1).c_str());
  }
}

void endProgressLine() {
  if (gOpen) std::fputc('\n', stderr);
  gOpen = false;
}

}  // namespace fv
