// uart_link.h — a hal::Uart (APC220 radio, Raspberry Pi UART, USB serial) as the
// MAVLink layer's ByteLink. Pure forwarding: the UART's transmit queue is the
// link's transmit buffer, so tx_space() is what the node checks before packing.
#pragma once

#include "comm/byte_link.h"
#include "hal/uart.h"

namespace ah::comm {

class UartLink final : public ByteLink {
public:
    explicit UartLink(hal::Uart &uart) : uart_(uart) {}
    size_t read(uint8_t *buf, size_t n) override { return uart_.read(buf, n); }
    size_t write(const uint8_t *buf, size_t n) override { return uart_.write(buf, n); }
    size_t tx_space() const override { return uart_.write_space(); }
    bool set_baud(uint32_t baud) override
    {
        hal::UartConfig c;
        c.baud = baud;
        return uart_.begin(c);
    }
    uint32_t baud() const override { return uart_.baud(); }

private:
    hal::Uart &uart_;
};

}  // namespace ah::comm
