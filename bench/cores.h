// dem-bench cores (cores.cpp): the gain a second thread can give on this machine, by kind of work.
#pragma once

namespace dem::bench {

// Prints, for SIMD arithmetic, dependent loads and a memory stream, the time of one thread alone
// and of two at once, and the work ratio; returns the exit status.
int cores(bool json);

}  // namespace dem::bench
