#pragma once
// Long work reports progress through this callback: done out of total units. Called from the
// calling thread only (workers count into an atomic that the caller polls), so a callback
// needs no locking. A null callback means no reporting.
#include <cstddef>
#include <functional>

namespace avs {
using ProgressFn = std::function<void(size_t done, size_t total)>;
}  // namespace avs
