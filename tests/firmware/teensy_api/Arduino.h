// Arduino.h — a host stand-in for the part of Teensyduino's API (cores/teensy4)
// that firmware/src/hal/teensy uses, so the HAL's own logic can be tested on the
// host. Names and signatures follow the core's headers (HardwareSerial.h,
// core_pins.h, imxrt.h); the behaviour is scripted by the test through the
// "fake" members. The real core is compiled against the same HAL by `make teensy`.
#pragma once

#include <cstddef>
#include <cstdint>

#define HIGH 1
#define LOW 0
#define INPUT 0
#define OUTPUT 1
#define INPUT_PULLUP 2
#define OUTPUT_OPENDRAIN 4
#define SERIAL_8N1 0x00

namespace fake {
extern uint32_t now_us;        // micros()
extern uint32_t us_per_call;   // how far micros() advances per call
extern int sda_level[64];      // digitalRead() of each pin
}  // namespace fake

uint32_t micros();
uint32_t millis();
void delayMicroseconds(uint32_t us);
void pinMode(uint8_t pin, uint8_t mode);
void digitalWrite(uint8_t pin, uint8_t value);
uint8_t digitalRead(uint8_t pin);

class HardwareSerial {  // the core's abstract base (no buffer or RS485 members)
public:
    virtual ~HardwareSerial() = default;
};

// Serial1..7 on the Teensy 4 (HardwareSerial.h: class HardwareSerialIMXRT)
class HardwareSerialIMXRT : public HardwareSerial {
public:
    void begin(uint32_t baud, uint16_t format = 0);
    void addMemoryForWrite(void *buffer, size_t length);
    void addMemoryForRead(void *buffer, size_t length);
    void transmitterEnable(uint8_t pin);
    int availableForWrite();
    size_t write(const uint8_t *buffer, size_t size);
    int available();
    int read();
    void flush() {}

    // scripted state the test reads back
    uint32_t fake_baud = 0;
    uint16_t fake_format = 0xFFFF;
    int fake_begins = 0;
    size_t fake_extra_tx = 0, fake_extra_rx = 0;
    int fake_de_pin = -1;
    int fake_tx_space = 40;
};

// USB serial (usb_serial.h: class usb_serial_class, object Serial)
class usb_serial_class {
public:
    void begin(long) {}
    int available() { return static_cast<int>(fake_rx_len - fake_rx_pos); }
    int read() { return fake_rx_pos < fake_rx_len ? fake_rx[fake_rx_pos++] : -1; }
    int availableForWrite() { return fake_tx_space; }
    size_t write(const uint8_t *buffer, size_t size);
    void print(const char *) {}
    void flush() {}

    uint8_t fake_rx[64] = {};
    size_t fake_rx_len = 0, fake_rx_pos = 0;
    int fake_tx_space = 64;
    size_t fake_tx_total = 0;
};
extern usb_serial_class Serial;

extern HardwareSerialIMXRT Serial1, Serial2, Serial3, Serial4, Serial5, Serial6, Serial7;

// LPUART register blocks (imxrt.h IMXRT_LPUARTn_ADDRESS); the STAT register sits at
// offset 0x14 of each
extern uint32_t fake_lpuart[9][8];
#define IMXRT_LPUART1_ADDRESS (reinterpret_cast<uintptr_t>(fake_lpuart[1]))
#define IMXRT_LPUART2_ADDRESS (reinterpret_cast<uintptr_t>(fake_lpuart[2]))
#define IMXRT_LPUART3_ADDRESS (reinterpret_cast<uintptr_t>(fake_lpuart[3]))
#define IMXRT_LPUART4_ADDRESS (reinterpret_cast<uintptr_t>(fake_lpuart[4]))
#define IMXRT_LPUART6_ADDRESS (reinterpret_cast<uintptr_t>(fake_lpuart[6]))
#define IMXRT_LPUART7_ADDRESS (reinterpret_cast<uintptr_t>(fake_lpuart[7]))
#define IMXRT_LPUART8_ADDRESS (reinterpret_cast<uintptr_t>(fake_lpuart[8]))
