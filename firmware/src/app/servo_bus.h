// servo_bus.h — who owns the Dynamixel UART, pass by pass: the XH430 chain (normal
// flight), the boot probe (the chain's set-up failed: where are the servos?), or the
// ground tool's pass-through (MAVLink SERIAL_CONTROL, disarmed only).
//
// Boot report: when no set-up succeeds at the bus rate, the probe PINGs the servo IDs
// and the factory ID 1 at every standard rate (57,600 first) and says what it found in
// STATUSTEXT ("Servo ID 1 at 57600 bps, bus 4000000" + "Servos: run aerohook servo
// setup") and in AH_JOINT_STATE.bus_status / found_baud / found_id. The probe runs
// again every kReprobeUs while the set-up keeps failing (servo power switched on after
// the Teensy's USB power); the STATUSTEXT is repeated only when the finding changes.
//
// Pass-through (what ArduPilot users know from GPS pass-through over MAVLink): a
// SERIAL_CONTROL with device SERIAL_CONTROL_SERIAL1 and flag EXCLUSIVE from a USB link
// stops the chain and hands the UART to the ground tool: each message's bytes go out on
// the bus (at its baudrate, 0 = unchanged), and with RESPOND what comes back within its
// timeout [ms] returns as SERIAL_CONTROL replies (MULTI: in 70-byte pieces as they fill,
// then the rest, possibly empty, when the window closes). Refused while armed; arming is
// refused while it runs (the ESCs stay at minimum). A message without EXCLUSIVE, or
// kPassIdleUs without any, gives the bus back: the chain sets up again at the bus rate.
#pragma once

#include <cstdint>

#include "dynamixel/bus_probe.h"
#include "dynamixel/xh430_chain.h"
#include "hal/uart.h"
#include "mavlink/node.h"

namespace ah::app {

enum class ServoBusStatus : uint8_t {  // = AH_SERVO_BUS_STATUS
    Running = 0,
    Probing = 1,
    NotFound = 2,
    WrongSettings = 3,
    SetupFailed = 4,
    Passthrough = 5,
};

class ServoBus {
public:
    static constexpr uint32_t kReprobeUs = 30000000;
    static constexpr uint32_t kPassIdleUs = 5000000;

    ServoBus(hal::Uart &uart, dxl::Xh430Chain &chain) : uart_(uart), chain_(chain), probe_(uart) {}
    // Opens the UART at the bus rate and starts the chain's set-up.
    bool begin(const dxl::ChainConfig &chain_cfg, uint32_t baud, int16_t de_pin, uint32_t now_us);
    // One pass: the chain, or the probe, or the pass-through.
    void step(uint32_t now_us, mav::Node &node, bool armed);

    ServoBusStatus status() const { return status_; }
    uint32_t found_baud() const { return found_baud_; }
    uint8_t found_id() const { return found_id_; }
    const dxl::ProbeResult &last_probe() const { return probe_.result(); }
    uint32_t probes() const { return probes_; }
    bool passthrough() const { return pass_; }

private:
    void pass_request(uint32_t now_us, mav::Node &node, bool armed);
    void pass_collect(uint32_t now_us, mav::Node &node);
    void pass_leave(uint32_t now_us, mav::Node &node);
    void finish_probe(uint32_t now_us, mav::Node &node);
    void report(mav::Node &node) const;
    void restart_chain(uint32_t now_us);
    bool configured_id(uint8_t id) const;

    hal::Uart &uart_;
    dxl::Xh430Chain &chain_;
    dxl::BusProbe probe_;
    dxl::ChainConfig chain_cfg_{};
    uint32_t baud_ = 0;
    int16_t de_pin_ = -1;
    ServoBusStatus status_ = ServoBusStatus::Running;
    uint32_t found_baud_ = 0;
    uint8_t found_id_ = 0;
    uint32_t next_probe_us_ = 0;
    uint32_t reported_ = 0;  // signature of the last finding reported (0: none yet)
    bool announce_ = false;  // say "set up and running" when the chain comes up
    uint32_t probes_ = 0;
    // pass-through
    bool pass_ = false;
    bool collecting_ = false;
    bool multi_ = false;
    int8_t pass_link_ = -1;
    uint32_t collect_until_us_ = 0;
    uint32_t last_request_us_ = 0;
    uint32_t refused_text_us_ = 0;
    bool refused_once_ = false;
    uint8_t pend_[70] = {};
    uint8_t pend_n_ = 0;
};

}  // namespace ah::app
