// teensy_api.cpp — the scripted behaviour behind the stand-in Arduino.h / Wire.h.
#include "Arduino.h"
#include "Wire.h"

namespace fake {
uint32_t now_us = 0;
uint32_t us_per_call = 1;
int sda_level[64] = {};
}  // namespace fake

uint32_t fake_lpuart[9][8] = {};

uint32_t micros() { return fake::now_us += fake::us_per_call; }
uint32_t millis() { return fake::now_us / 1000u; }
void delayMicroseconds(uint32_t us) { fake::now_us += us; }
void pinMode(uint8_t, uint8_t) {}
void digitalWrite(uint8_t, uint8_t) {}
uint8_t digitalRead(uint8_t pin) { return static_cast<uint8_t>(pin < 64 ? fake::sda_level[pin] : HIGH); }

void HardwareSerialIMXRT::begin(uint32_t baud, uint16_t format)
{
    fake_baud = baud;
    fake_format = format;
    ++fake_begins;
}
void HardwareSerialIMXRT::addMemoryForWrite(void *, size_t n) { fake_extra_tx += n; }
void HardwareSerialIMXRT::addMemoryForRead(void *, size_t n) { fake_extra_rx += n; }
void HardwareSerialIMXRT::transmitterEnable(uint8_t pin) { fake_de_pin = pin; }
int HardwareSerialIMXRT::availableForWrite() { return fake_tx_space; }
size_t HardwareSerialIMXRT::write(const uint8_t *, size_t n) { return n; }
int HardwareSerialIMXRT::available() { return 0; }
int HardwareSerialIMXRT::read() { return -1; }

size_t usb_serial_class::write(const uint8_t *, size_t n)
{
    fake_tx_total += n;
    return n;
}
usb_serial_class Serial;

HardwareSerialIMXRT Serial1, Serial2, Serial3, Serial4, Serial5, Serial6, Serial7;

size_t TwoWire::write(const uint8_t *, size_t n)
{
    fake_tx_len += n;
    return n;
}
uint8_t TwoWire::endTransmission(uint8_t) { return fake_end_code; }
uint8_t TwoWire::requestFrom(uint8_t, uint8_t quantity, uint8_t)
{
    if (fake_rx == Rx::not_idle) return 4;  // WireIMXRT: wait_idle() failed, buffer untouched
    const size_t n = fake_rx == Rx::short_by_two ? (quantity > 2 ? quantity - 2u : 0u) : quantity;
    for (size_t i = 0; i < n; ++i) rx_[i] = fake_data[i];
    rx_len_ = n;
    rx_pos_ = 0;
    return static_cast<uint8_t>(n);
}

TwoWire Wire, Wire1, Wire2;
