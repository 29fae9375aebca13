// uart.h — a serial port as the firmware sees it: non-blocking, fixed buffers,
// optional RS485 direction control, and "has the last stop bit left the wire".
//
// Implementations: hal/teensy/teensy_uart.* (HardwareSerial + transmitterEnable)
// and firmware/hostlib/sim_uart.* (byte streams a test or the simulator connects to).
// Callers never wait inside the HAL: write() queues what fits and returns, read()
// returns what has arrived. Half-duplex users (Dynamixel on an SP3485) check
// tx_complete() before they expect the far end to answer, because the transceiver
// only releases the bus (DE low) after the last stop bit.
#pragma once

#include <cstddef>
#include <cstdint>

namespace ah::hal {

struct UartConfig {
    uint32_t baud = 115200;
    // RS485 driver-enable pin (DE and /RE tied; HIGH while transmitting), -1 = none.
    int16_t rs485_de_pin = -1;
};

class Uart {
public:
    // (Re)opens the port; returns false if the baud rate cannot be generated
    // within 3 % (the Teensy 4 LPUART cannot make 4.5 Mbps, i.MX RT1060 reference manual, LPUART BAUD).
    virtual bool begin(const UartConfig &cfg) = 0;
    virtual uint32_t baud() const = 0;

    // Queues up to n bytes for transmission; returns how many were queued.
    virtual size_t write(const uint8_t *data, size_t n) = 0;
    // Free space in the transmit queue.
    virtual size_t write_space() const = 0;
    // True once every queued byte, including the last stop bit, has been sent and
    // the RS485 driver is released.
    virtual bool tx_complete() const = 0;

    // Copies up to n received bytes; returns how many.
    virtual size_t read(uint8_t *out, size_t n) = 0;
    virtual size_t available() const = 0;
    // Drops everything received so far (stale bytes before a new transaction).
    virtual void discard_input() = 0;

    // Microseconds one byte (8N1: 10 bits) takes on the wire at the current baud.
    uint32_t byte_time_us() const
    {
        const uint32_t b = baud();
        return b == 0 ? 0u : static_cast<uint32_t>((10000000ull + b - 1) / b);
    }

protected:
    ~Uart() = default;  // never deleted through the interface (no heap)
};

}  // namespace ah::hal
