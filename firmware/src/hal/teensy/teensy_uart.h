// teensy_uart.h — hal::Uart on a Teensy 4 HardwareSerial (Serial1..7).
#pragma once

#include "hal/uart.h"

namespace ah::hal {

// The port for Serial<number> (1..7), or nullptr. Each port gets 256-byte transmit
// and receive buffers (addMemoryFor*): the stock 40-byte transmit buffer of
// Serial2..7 is smaller than one Dynamixel sync-write of the whole arm.
Uart *teensy_uart(uint8_t serial_number);
// USB serial (CDC ACM) as a hal::Uart: no line rate, never blocks.
Uart *teensy_usb_uart();

}  // namespace ah::hal
