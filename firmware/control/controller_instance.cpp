#include "firmware/control/controller.hpp"

namespace needle::control {
namespace {
// Static storage: the GP windows alone are ~1 MB, far beyond any thread stack.
Controller g_controller;
}  // namespace

Controller& controller_instance() { return g_controller; }

}  // namespace needle::control
