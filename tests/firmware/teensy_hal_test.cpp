// teensy_hal_test.cpp — the Teensy HAL (firmware/src/hal/teensy: Wire and UART)
// built on the host against the stand-in Teensyduino API in teensy_api/, driven
// through every result code the Teensy 4 Wire library has and the UART set-up the
// radio and servo bus depend on. Prints "N passed, M failed"; exit 1 on a failure.
#include <cstdio>
#include <cstring>
#include <initializer_list>

#include "Arduino.h"
#include "Wire.h"
#include "hal/i2c.h"
#include "comm/uart_link.h"
#include "hal/teensy/teensy_uart.h"

using ah::hal::I2cStatus;

static int g_pass = 0, g_fail = 0;
#define CHECK(cond)                                                          \
    do {                                                                     \
        if (cond) {                                                          \
            ++g_pass;                                                        \
        } else {                                                             \
            ++g_fail;                                                        \
            std::printf("FAIL %s:%d: %s\n", __FILE__, __LINE__, #cond);      \
        }                                                                    \
    } while (0)

namespace {
constexpr uint8_t kSda = 18;  // Wire's SDA pin on the Teensy 4.0
constexpr uint32_t kTimeout = 1000;

I2cStatus read4(uint8_t *rx, uint32_t timeout = kTimeout)
{
    const uint8_t reg = 0x22;
    return ah::hal::i2c_bus(ah::hal::I2cPort::wire).transfer(0x6A, &reg, 1, rx, 4, timeout);
}

void reset_wire()
{
    Wire.fake_end_code = 0;
    Wire.fake_rx = TwoWire::Rx::all;
    fake::sda_level[kSda] = HIGH;
    fake::us_per_call = 1;
}

void test_wire_codes()
{
    ah::hal::I2cBus &bus = ah::hal::i2c_bus(ah::hal::I2cPort::wire);
    uint8_t rx[4];
    reset_wire();
    for (int i = 0; i < 4; ++i) Wire.fake_data[i] = static_cast<uint8_t>(0xA0 + i);
    std::memset(rx, 0, sizeof rx);
    CHECK(read4(rx) == I2cStatus::ok);
    CHECK(rx[0] == 0xA0 && rx[3] == 0xA3);
    CHECK(Wire.fake_begins == 1 && Wire.fake_clock == 400000u);

    // endTransmission codes, SDA released: 1 too long, 2 NACK, 3 (Arduino's data
    // NACK, never sent by the Teensy 4 Wire), 4 busy/arbitration/timeout, 5 FIFO error
    const struct {
        uint8_t code;
        I2cStatus want;
    } end_codes[] = {{1, I2cStatus::bad_arg}, {2, I2cStatus::nak}, {3, I2cStatus::nak},
                     {4, I2cStatus::timeout}, {5, I2cStatus::timeout}, {9, I2cStatus::timeout}};
    for (const auto &c : end_codes) {
        reset_wire();
        Wire.fake_end_code = c.code;
        const uint32_t before = bus.counters().wire_code[c.code < 6 ? c.code : 0];
        CHECK(read4(rx) == c.want);
        CHECK(bus.counters().wire_code[c.code < 6 ? c.code : 0] == before + 1);
    }
    // the same codes with SDA held low: a stuck bus, whatever the code said
    for (uint8_t code : {2, 4, 5}) {
        reset_wire();
        Wire.fake_end_code = code;
        fake::sda_level[kSda] = LOW;
        CHECK(read4(rx) == I2cStatus::bus_stuck);
    }

    // requestFrom() returning its "bus not idle" code 4 for a 4-byte read: not data
    reset_wire();
    Wire.fake_rx = TwoWire::Rx::not_idle;
    std::memset(rx, 0x55, sizeof rx);
    const uint32_t stale_before = bus.counters().wire_code[7];
    CHECK(read4(rx) == I2cStatus::timeout);
    CHECK(rx[0] == 0x55 && rx[3] == 0x55);  // nothing copied
    CHECK(bus.counters().wire_code[7] == stale_before + 1);
    fake::sda_level[kSda] = LOW;
    CHECK(read4(rx) == I2cStatus::bus_stuck);

    // a short read (address NACKed mid-way, arbitration lost)
    reset_wire();
    Wire.fake_rx = TwoWire::Rx::short_by_two;
    const uint32_t short_before = bus.counters().wire_code[6];
    CHECK(read4(rx) == I2cStatus::nak);
    CHECK(bus.counters().wire_code[6] == short_before + 1);
    CHECK(Wire.available() == 0);  // drained: nothing stale for the next read

    // a transfer that completes but takes longer than asked
    reset_wire();
    fake::us_per_call = 600;  // t0 and the end: 600 us apart
    CHECK(read4(rx, 500) == I2cStatus::timeout);

    // arguments beyond the 32-byte Wire buffer
    reset_wire();
    uint8_t big[40] = {};
    CHECK(bus.transfer(0x6A, big, 40, nullptr, 0, kTimeout) == I2cStatus::bad_arg);

    // every outcome counted once, by status
    const ah::hal::I2cCounters &k = bus.counters();
    CHECK(k.transfers == 1u + 6u + 3u + 2u + 1u + 1u + 1u);
    CHECK(k.bad_arg == 2u && k.nak == 3u && k.bus_stuck == 4u && k.timeout == 5u);
    CHECK(k.errors() == k.transfers - 1u);
}

void test_uart()
{
    ah::hal::Uart *radio = ah::hal::teensy_uart(2);
    CHECK(radio != nullptr);
    CHECK(ah::hal::teensy_uart(0) == nullptr && ah::hal::teensy_uart(8) == nullptr);
    ah::hal::UartConfig c;
    c.baud = 9600;
    CHECK(radio->begin(c));
    CHECK(Serial2.fake_baud == 9600u && Serial2.fake_format == SERIAL_8N1);
    CHECK(radio->baud() == 9600u);
    CHECK(Serial2.fake_extra_tx == 256u && Serial2.fake_extra_rx == 256u);
    CHECK(Serial2.fake_de_pin == -1);
    c.baud = 57600;
    CHECK(radio->begin(c));  // a new rate reopens the port; the extra buffers are added once
    CHECK(Serial2.fake_baud == 57600u && Serial2.fake_begins == 2);
    CHECK(Serial2.fake_extra_tx == 256u);
    // a rate the LPUART cannot make within 3 % is refused and the port left as it was
    c.baud = 4500000;
    CHECK(!radio->begin(c));
    CHECK(Serial2.fake_baud == 57600u && Serial2.fake_begins == 2);

    // the MAVLink node sets a link's line rate through UartLink (RADIO_BAUD at boot and
    // on change): it reaches HardwareSerialIMXRT::begin
    ah::comm::UartLink link(*radio);
    CHECK(link.set_baud(19200));
    CHECK(Serial2.fake_baud == 19200u && link.baud() == 19200u);
    CHECK(!link.set_baud(4500000) && Serial2.fake_baud == 19200u);

    // the servo bus: RS485 direction pin handed to transmitterEnable()
    ah::hal::Uart *dxl = ah::hal::teensy_uart(1);
    ah::hal::UartConfig d;
    d.baud = 4000000;
    d.rs485_de_pin = 2;
    CHECK(dxl->begin(d));
    CHECK(Serial1.fake_baud == 4000000u && Serial1.fake_de_pin == 2);
    CHECK(Serial2.fake_de_pin == -1);

    // tx_complete(): the software queue back at its idle level and the LPUART TC flag
    Serial1.fake_tx_space = 40;
    CHECK(dxl->begin(d));
    fake_lpuart[6][0x14 / 4] = 0;
    CHECK(!dxl->tx_complete());
    fake_lpuart[6][0x14 / 4] = 1u << 22;
    CHECK(dxl->tx_complete());
    Serial1.fake_tx_space = 10;
    CHECK(!dxl->tx_complete());
}

void test_usb()
{
    ah::hal::Uart *usb = ah::hal::teensy_usb_uart();
    ah::comm::UartLink link(*usb);
    CHECK(link.baud() == 0u);           // no line rate: the node never sets one
    CHECK(!link.set_baud(57600) || usb->baud() == 0u);
    Serial.fake_tx_space = 10;
    const uint8_t frame[40] = {0xFD};
    CHECK(link.tx_space() == 10u);
    CHECK(link.write(frame, sizeof frame) == 10u && Serial.fake_tx_total == 10u);  // never more than fits
    Serial.fake_tx_space = 0;
    CHECK(link.write(frame, sizeof frame) == 0u);
    const uint8_t in[3] = {1, 2, 3};
    for (int i = 0; i < 3; ++i) Serial.fake_rx[i] = in[i];
    Serial.fake_rx_len = 3;
    uint8_t got[8];
    CHECK(link.read(got, sizeof got) == 3u && got[2] == 3);
}
}  // namespace

namespace ah::hal {
// the Teensy main's definitions, which this test does not link
uint32_t micros() { return ::micros(); }
}  // namespace ah::hal

int main()
{
    test_wire_codes();
    test_uart();
    test_usb();
    std::printf("%d passed, %d failed\n", g_pass, g_fail);
    return g_fail == 0 ? 0 : 1;
}
