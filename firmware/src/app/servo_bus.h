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

private:
    void finish_probe(uint32_t now_us, mav::Node &node);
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
    uint32_t probes_ = 0;
};

}  // namespace ah::app
