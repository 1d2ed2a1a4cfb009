// How a long off-line computation (extraction, replay, recording) tells its
// caller how far it is: the fraction done in [0, 1] and the stage it works
// on, called on the computation's (the caller's) thread. Empty: not told.
#pragma once

#include <functional>
#include <string_view>

namespace gearshift {

using ProgressCallback = std::function<void(double fraction, std::string_view stage)>;

}  // namespace gearshift
