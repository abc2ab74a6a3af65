#pragma once
// The controller's I/O buffers live in hal/robot/buffered_io.hpp (shared with the product).
#include "hal/robot/buffered_io.hpp"

namespace needle::runner {
using BufferedIo = hal::BufferedIo;
}  // namespace needle::runner
