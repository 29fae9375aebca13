// gpio_watchdog_teensy.cpp — hal GPIO over Arduino pin calls, and the i.MX RT1062
// WDOG1 watchdog driven through its registers (reference manual, WDOG chapter).
// Teensyduino only; not built by `make target`.
#include <Arduino.h>

#include "hal/gpio.h"
#include "hal/watchdog.h"

namespace ah::hal {

void gpio_mode(uint8_t pin, PinMode mode)
{
    switch (mode) {
    case PinMode::input: pinMode(pin, INPUT); break;
    case PinMode::input_pullup: pinMode(pin, INPUT_PULLUP); break;
    case PinMode::output: pinMode(pin, OUTPUT); break;
    case PinMode::output_open_drain: pinMode(pin, OUTPUT_OPENDRAIN); break;
    }
}
void gpio_write(uint8_t pin, bool high) { digitalWrite(pin, high ? HIGH : LOW); }
bool gpio_read(uint8_t pin) { return digitalRead(pin) == HIGH; }

namespace {
// WDOG1 at 0x400B8000: 16-bit WCR (+0), WSR (+2), WRSR (+4), WICR (+6), WMCR (+8)
volatile uint16_t &wdog1(uint32_t off) { return *reinterpret_cast<volatile uint16_t *>(0x400B8000u + off); }
constexpr uint32_t WCR = 0, WSR = 2, WRSR = 4, WMCR = 8;
constexpr uint16_t WCR_WDE = 1u << 2, WCR_WDT = 1u << 3, WCR_SRS = 1u << 4, WCR_WDA = 1u << 5;
constexpr uint16_t WRSR_TOUT = 1u << 1;
// CCM_CCGR3 (0x400FC074) CG8 gates the WDOG1 clock
volatile uint32_t &ccm_ccgr3() { return *reinterpret_cast<volatile uint32_t *>(0x400FC074u); }
bool g_reset_by_watchdog = (wdog1(WRSR) & WRSR_TOUT) != 0;  // latched before anything runs
}  // namespace

void watchdog_start(uint32_t timeout_ms)
{
    ccm_ccgr3() |= 3u << 16;
    wdog1(WMCR) = 0;  // no power-down counter
    // timeout = (WT + 1) * 0.5 s, WT 0..255
    uint32_t wt = (timeout_ms + 499u) / 500u;
    wt = wt ? wt - 1 : 0;
    if (wt > 255) wt = 255;
    // SRS and WDA stay 1 (0 would request a software reset / assert WDOG_B now)
    wdog1(WCR) = static_cast<uint16_t>(wt << 8 | WCR_SRS | WCR_WDA | WCR_WDT | WCR_WDE);
    watchdog_kick();
}

void watchdog_kick()
{
    wdog1(WSR) = 0x5555;
    wdog1(WSR) = 0xAAAA;
}

bool watchdog_caused_reset() { return g_reset_by_watchdog; }

}  // namespace ah::hal
