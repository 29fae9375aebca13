// teensy_uart.cpp — hal::Uart over Teensyduino's HardwareSerial (Teensy 4 only).
//
// RS485 direction: HardwareSerial::transmitterEnable(pin) raises the pin when a byte
// is queued and drops it from the LPUART "transmission complete" interrupt, so the
// SP3485's DE + /RE release the bus right after the last stop bit (SP3485 datasheet, driver enable timing; Teensyduino transmitterEnable).
// tx_complete() reads the same TC flag plus the software buffer level, because
// HardwareSerial keeps its own "transmitting" flag private.
#include <Arduino.h>

#include "hal/lpuart_baud.h"
#include "hal/teensy/teensy_uart.h"

namespace ah::hal {
namespace {

constexpr size_t kExtraBuffer = 256;
// LPUART STAT register (offset 0x14) and its Transmission Complete flag (bit 22),
// i.MX RT1060 reference manual; addresses from Teensyduino's imxrt.h.
constexpr uint32_t kStatOffset = 0x14;
constexpr uint32_t kStatTc = 1u << 22;
inline volatile uint32_t *stat_reg(uintptr_t base) { return reinterpret_cast<volatile uint32_t *>(base + kStatOffset); }

// The byte moving both kinds of port share: the core's Stream interface (available,
// read, availableForWrite, write). Nothing here blocks: write() queues what fits.
template <class S>
class StreamUart : public Uart {
public:
    explicit StreamUart(S &s) : s_(s) {}
    size_t write(const uint8_t *data, size_t n) override
    {
        const size_t space = write_space();
        if (n > space) n = space;
        return n ? s_.write(data, n) : 0u;  // fits, so the core does not wait
    }
    size_t write_space() const override
    {
        const int space = s_.availableForWrite();
        return space > 0 ? static_cast<size_t>(space) : 0u;
    }
    size_t read(uint8_t *out, size_t n) override
    {
        size_t k = 0;
        while (k < n && s_.available() > 0) out[k++] = static_cast<uint8_t>(s_.read());
        return k;
    }
    size_t available() const override
    {
        const int a = s_.available();
        return a > 0 ? static_cast<size_t>(a) : 0u;
    }
    void discard_input() override
    {
        while (s_.available() > 0) (void)s_.read();
    }

protected:
    ~StreamUart() = default;
    S &s_;
};

class TeensyUart final : public StreamUart<HardwareSerialIMXRT> {
public:
    TeensyUart(HardwareSerialIMXRT &serial, volatile uint32_t *stat) : StreamUart(serial), stat_(stat) {}

    bool begin(const UartConfig &cfg) override
    {
        if (!lpuart_baud_ok(cfg.baud)) return false;
        if (!buffers_added_) {
            s_.addMemoryForWrite(tx_extra_, sizeof tx_extra_);
            s_.addMemoryForRead(rx_extra_, sizeof rx_extra_);
            buffers_added_ = true;
        }
        s_.begin(cfg.baud, SERIAL_8N1);
        if (cfg.rs485_de_pin >= 0) s_.transmitterEnable(static_cast<uint8_t>(cfg.rs485_de_pin));
        baud_ = cfg.baud;
        empty_space_ = s_.availableForWrite();  // the level that means "buffer empty"
        return true;
    }
    uint32_t baud() const override { return baud_; }
    bool tx_complete() const override
    {
        return s_.availableForWrite() >= empty_space_ && (*stat_ & kStatTc) != 0;
    }

private:
    volatile uint32_t *stat_;
    uint32_t baud_ = 0;
    int empty_space_ = 0;
    bool buffers_added_ = false;
    uint8_t tx_extra_[kExtraBuffer];
    uint8_t rx_extra_[kExtraBuffer];
};

// USB serial (the core's usb_serial_class `Serial`, CDC ACM): the ground station's
// and HIL's link over the cable. It has no line rate (baud() 0: the MAVLink node never
// sets one) and no half-duplex turnaround; write() queues only what fits in the
// core's transmit buffers (usb_serial_write_buffer_free).
class TeensyUsb final : public StreamUart<usb_serial_class> {
public:
    TeensyUsb() : StreamUart(Serial) {}
    bool begin(const UartConfig &) override { return true; }
    uint32_t baud() const override { return 0; }
    bool tx_complete() const override { return true; }
};

TeensyUsb g_usb;

// Serial<n> -> LPUART (i.MX RT1060 reference manual / the core's HardwareSerial<n>.cpp).
TeensyUart g_uart1(Serial1, stat_reg(IMXRT_LPUART6_ADDRESS));
TeensyUart g_uart2(Serial2, stat_reg(IMXRT_LPUART4_ADDRESS));
TeensyUart g_uart3(Serial3, stat_reg(IMXRT_LPUART2_ADDRESS));
TeensyUart g_uart4(Serial4, stat_reg(IMXRT_LPUART3_ADDRESS));
TeensyUart g_uart5(Serial5, stat_reg(IMXRT_LPUART8_ADDRESS));
TeensyUart g_uart6(Serial6, stat_reg(IMXRT_LPUART1_ADDRESS));
TeensyUart g_uart7(Serial7, stat_reg(IMXRT_LPUART7_ADDRESS));

}  // namespace

Uart *teensy_usb_uart() { return &g_usb; }

Uart *teensy_uart(uint8_t serial_number)
{
    switch (serial_number) {
    case 1: return &g_uart1;
    case 2: return &g_uart2;
    case 3: return &g_uart3;
    case 4: return &g_uart4;
    case 5: return &g_uart5;
    case 6: return &g_uart6;
    case 7: return &g_uart7;
    default: return nullptr;
    }
}

}  // namespace ah::hal
