// teensy_main.cpp — Arduino entry points and the Teensy HAL (Teensyduino only).
// Built by PlatformIO's [env:teensy40]; excluded from `make target` and SITL.
//
// Ports (docs/bringup.md has the wiring): Serial1 RS485 to the XH430 chain (SP3485
// DE/RE on pin 2), Serial2 the APC220 radio, Serial3 the Raspberry Pi (camera
// poses), USB serial a third MAVLink link, Wire for every sensor, FlexPWM2 for the ESCs. The radio and Pi UARTs are
// opened by the MAVLink node at RADIO_BAUD / COMP_BAUD (at boot and on change).
#include <Arduino.h>

#include <new>

#include "app/flight_app.h"
#include "comm/uart_link.h"
#include "hal/hal.h"
#include "hal/i2c.h"
#include "hal/teensy/teensy_eeprom.h"
#include "hal/teensy/teensy_pwm.h"
#include "hal/teensy/teensy_uart.h"
#include "hal/watchdog.h"
#include "hal/flashmem.h"

namespace ah::hal {
uint32_t micros() { return ::micros(); }
void debug_write(const char *text) { Serial.print(text); }
}  // namespace ah::hal

namespace {
constexpr uint8_t kDxlSerial = 1, kRadioSerial = 2, kPiSerial = 3;
constexpr int16_t kDxlDePin = 2;

ah::hal::teensy::EepromStorage g_storage;
// constructed in setup() once the UARTs exist (static storage: no heap)
alignas(ah::app::FlightApp) unsigned char g_app_mem[sizeof(ah::app::FlightApp)];
alignas(ah::comm::UartLink) unsigned char g_radio_mem[sizeof(ah::comm::UartLink)];
alignas(ah::comm::UartLink) unsigned char g_pi_mem[sizeof(ah::comm::UartLink)];
alignas(ah::comm::UartLink) unsigned char g_usb_mem[sizeof(ah::comm::UartLink)];
ah::app::FlightApp *g_app = nullptr;
}  // namespace

AH_FLASHMEM void setup()
{
    Serial.begin(115200);
    ah::hal::Uart *dxl = ah::hal::teensy_uart(kDxlSerial);
    ah::hal::Uart *radio = ah::hal::teensy_uart(kRadioSerial);
    ah::hal::Uart *pi = ah::hal::teensy_uart(kPiSerial);

    ah::app::AppIo io;
    io.lsm_bus = io.gy87_bus = io.lis_bus = io.bmp388_bus = &ah::hal::i2c_bus(ah::hal::I2cPort::wire);
    io.links[0] = new (g_radio_mem) ah::comm::UartLink(*radio);
    io.link_kinds[0] = ah::mav::LinkKind::Radio;
    io.links[1] = new (g_pi_mem) ah::comm::UartLink(*pi);
    io.link_kinds[1] = ah::mav::LinkKind::Companion;
    // USB: the ground station on the bench, HIL, parameters and the servo pass-through
    // (the console text of debug_write shares it; MAVLink parsers skip it)
    io.links[2] = new (g_usb_mem) ah::comm::UartLink(*ah::hal::teensy_usb_uart());
    io.link_kinds[2] = ah::mav::LinkKind::Usb;
    io.n_links = 3;
    io.storage = &g_storage;
    io.reset_cause = ah::hal::watchdog_caused_reset() ? ah::esc::ResetCause::Watchdog : ah::esc::ResetCause::PowerOn;
    ah::app::AppConfig cfg;
    cfg.dxl_de_pin = kDxlDePin;
    g_app = new (g_app_mem) ah::app::FlightApp(*dxl, ah::hal::teensy_pwm());
    g_app->setup(io, cfg, ::micros());
    ah::hal::watchdog_start(100);
}

void loop()
{
    g_app->run();  // returns at once when no task is due
    ah::hal::watchdog_kick();
    // a reboot command (MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, disarmed only): give the
    // COMMAND_ACK 100 ms to leave the radio (~20 bytes at 57600 baud), then a system
    // reset through the Cortex-M7 AIRCR (SYSRESETREQ); the parameters are in EEPROM
    static uint32_t reboot_at_ms = 0;
    if (g_app->reboot_requested()) {
        if (reboot_at_ms == 0) {
            reboot_at_ms = ::millis() + 100;
        } else if (static_cast<int32_t>(::millis() - reboot_at_ms) >= 0) {
            Serial.flush();
            SCB_AIRCR = 0x05FA0004;
        }
    }
}
