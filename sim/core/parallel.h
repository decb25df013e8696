// Loops shorter than this run on one thread: below it, waking threads costs more than it saves.
#pragma once
#include <cstddef>

namespace dem {
inline constexpr std::ptrdiff_t kParallelMinItems = 4096;
}
