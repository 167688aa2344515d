#pragma once
// One progress line on stderr, redrawn in place ("\r") on a terminal and written as
// plain lines into a log: shared by the headless run and fv-bench, so whatever else
// is said meanwhile (an error, the renderer's warnings) first ends the open line
// instead of landing at its end.

#include <string>

namespace fv {

// Whether stderr is a terminal (redraws) or a file or pipe (plain lines).
bool progressRedraws();
// Shows `text` as the progress line: redrawn in place on a terminal, else a line.
void showProgressLine(const std::string& text);
// Ends the line showProgressLine left open, if one is.
void endProgressLine();

}  // namespace fv
