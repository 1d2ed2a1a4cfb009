// The EtherCAT device (src/gearshift/ethercat_device) as a session's bus device.
#pragma once

#include <memory>
#include <string>

#include "gearshift/ethercat/transport.hpp"
#include "gearshift/session/bus_device.hpp"
#include "gearshift/sim/lever_model.hpp"

namespace gearshift::session {

// Opens two drives on `interface` (a raw socket; or on `transport` when
// given, for tests) with the preset `model` at the bus's rate, up to OP with the
// drives disabled and the device's own cycle keeping the bus alive. Throws
// a one-line error (InputError for what the user gave, ethercat::master::
// Error for what the bus answered).
std::unique_ptr<BusDevice> open_ethercat_bus_device(const std::string& interface,
                                                    const sim::LeverModel& model,
                                                    const BusDeviceSettings& bus,
                                                    ethercat::Transport* transport = nullptr);

}  // namespace gearshift::session
