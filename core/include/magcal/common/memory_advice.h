#pragma once
// Advice to the kernel about large buffers that are about to be filled.

#include <cstddef>

namespace magcal {

/// Asks for transparent huge pages over the 2 MiB-aligned interior of [data, data + bytes)
/// before it is first touched: on a virtual machine a 4 KiB page fault costs microseconds,
/// so filling a 44 MB body or sample table page by page took a third of the time. Advice
/// only (ignored where huge pages are off or the range holds no whole huge page).
void AdviseHugePages(void* data, std::size_t bytes);

}  // namespace magcal
