// app_board.h — the C++ face of app_api.cpp for a host program that runs the flight
// application on the simulation HAL with ports of its own: the standalone SITL binary
// (firmware/sitl) puts its UDP and serial links and its parameter file where the
// library's in-memory links and EEPROM image would be, and reads the application back.
// Python never reads this header (it is C++).
#pragma once

#include "app/flight_app.h"
#include "comm/byte_link.h"
#include "mavlink/node.h"
#include "mavlink/storage.h"

namespace ah::hostlib {

struct BoardPorts {
    comm::ByteLink *links[mav::Node::kMaxLinks] = {};  // null slots are not wired
    mav::LinkKind kinds[mav::Node::kMaxLinks] = {};
    mav::Storage *storage = nullptr;  // the parameter store; null: the in-memory EEPROM image
};

// The ports every later ah_app_create (and the rebuild after a reboot) of the selected
// instance wires in; nullptr: the in-memory links and image again. The caller keeps
// them alive while the instance runs.
void set_board_ports(const BoardPorts *ports);

// The selected instance's application (null before ah_app_create).
app::FlightApp *board_app();

}  // namespace ah::hostlib
