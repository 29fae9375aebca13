// servo_bus.cpp — chain / boot probe / pass-through on the Dynamixel UART (see servo_bus.h).
#include "app/servo_bus.h"

#include "mavlink/text.h"
#include "hal/flashmem.h"

namespace ah::app {
namespace {

bool due(uint32_t now, uint32_t at) { return static_cast<int32_t>(now - at) >= 0; }

}  // namespace

AH_FLASHMEM bool ServoBus::begin(const dxl::ChainConfig &chain_cfg, uint32_t baud, int16_t de_pin, uint32_t now_us)
{
    chain_cfg_ = chain_cfg;
    baud_ = baud;
    de_pin_ = de_pin;
    status_ = ServoBusStatus::Running;
    found_baud_ = 0;
    found_id_ = 0;
    next_probe_us_ = now_us;  // the first failed set-up probes at once
    reported_ = 0;
    announce_ = false;
    probes_ = 0;
    hal::UartConfig uc;
    uc.baud = baud;
    uc.rs485_de_pin = de_pin;
    const bool ok = uart_.begin(uc);
    return chain_.begin(chain_cfg_, now_us) && ok;
}

bool ServoBus::configured_id(uint8_t id) const
{
    for (uint8_t k = 0; k < chain_cfg_.n_servos; ++k)
        if (chain_cfg_.ids[k] == id) return true;
    return false;
}

void ServoBus::restart_chain(uint32_t now_us)
{
    hal::UartConfig uc;
    uc.baud = baud_;
    uc.rs485_de_pin = de_pin_;
    (void)uart_.begin(uc);
    (void)chain_.begin(chain_cfg_, now_us);
}

void ServoBus::step(uint32_t now_us, mav::Node &node, bool armed)
{
    if (node.outputs().serial.fresh && !collecting_) pass_request(now_us, node, armed);
    if (pass_) {
        if (collecting_) {
            pass_collect(now_us, node);
        } else if (due(now_us, last_request_us_ + kPassIdleUs)) {
            pass_leave(now_us, node);  // the tool went away without handing the bus back
        }
        return;
    }
    if (probe_.active()) {
        if (probe_.step(now_us)) finish_probe(now_us, node);
        return;
    }
    chain_.step(now_us);
    if (chain_.phase() == dxl::ChainPhase::Running) {
        if (announce_) node.statustext(MAV_SEVERITY_INFO, "Servos: set up and running");
        announce_ = false;
        status_ = ServoBusStatus::Running;
        found_baud_ = 0;
        found_id_ = 0;
        reported_ = 0;
        return;
    }
    if (chain_.phase() != dxl::ChainPhase::SetupFailed || chain_.bus().state() == dxl::BusState::Busy) return;
    if (!due(now_us, next_probe_us_)) return;
    if (probe_.start(chain_cfg_.ids, chain_cfg_.n_servos, de_pin_, now_us)) {
        ++probes_;
        if (status_ == ServoBusStatus::Running) status_ = ServoBusStatus::Probing;
    } else {
        next_probe_us_ = now_us + kReprobeUs;
    }
}

// What the sweep found -> status, AH_JOINT_STATE fields, STATUSTEXT (on change only);
// then the bus rate again and a fresh set-up.
void ServoBus::finish_probe(uint32_t now_us, mav::Node &node)
{
    const dxl::ProbeResult &r = probe_.result();
    found_baud_ = 0;
    found_id_ = 0;
    uint32_t sig = 0x811C9DC5u;  // FNV-1a over the finding
    auto mix = [&sig](uint32_t v) {
        for (int k = 0; k < 4; ++k) {
            sig ^= (v >> (8 * k)) & 0xFFu;
            sig *= 16777619u;
        }
    };
    size_t wrong = 0;
    for (size_t k = 0; k < r.n_hits; ++k) {
        const dxl::ProbeHit &h = r.hits[k];
        mix(h.baud);
        mix(h.id);
        if (h.baud == baud_ && configured_id(h.id)) continue;
        if (wrong++ == 0) {
            found_baud_ = h.baud;
            found_id_ = h.id;
        }
    }
    status_ = r.n_hits == 0 ? ServoBusStatus::NotFound
              : wrong > 0   ? ServoBusStatus::WrongSettings
                            : ServoBusStatus::SetupFailed;
    mix(static_cast<uint32_t>(status_));
    if (sig == 0) sig = 1;
    if (sig != reported_) {
        reported_ = sig;
        report(node);
        announce_ = true;  // and say so once it is fixed
    }
    next_probe_us_ = now_us + kReprobeUs;
    restart_chain(now_us);
}

// The finding in words: each servo at the wrong rate / ID, each configured ID that
// answered nowhere, and what to do (STATUSTEXT is 50 characters: one fact per line).
void ServoBus::report(mav::Node &node) const
{
    const dxl::ProbeResult &r = probe_.result();
    if (status_ == ServoBusStatus::NotFound) {
        node.statustext(MAV_SEVERITY_CRITICAL, "Servos: none answers at any rate (12 V? A/B?)");
        return;
    }
    for (size_t k = 0; k < r.n_hits; ++k) {
        const dxl::ProbeHit &h = r.hits[k];
        if (h.baud == baud_ && configured_id(h.id)) continue;
        mav::TextBuf t;  // "Servo ID 1 at 57600 bps, bus 4000000" fits the 50 characters
        t.add("Servo ID ").add_num(h.id, 0).add(" at ").add_num(h.baud, 0).add(" bps, bus ").add_num(baud_, 0);
        node.statustext(MAV_SEVERITY_CRITICAL, t.c_str());
    }
    bool all_here = true;
    for (uint8_t k = 0; k < chain_cfg_.n_servos; ++k) {
        bool seen = false;
        for (size_t i = 0; i < r.n_hits; ++i) seen = seen || r.hits[i].id == chain_cfg_.ids[k];
        if (seen) continue;
        all_here = false;
        mav::TextBuf t;
        t.add("Servo ID ").add_num(chain_cfg_.ids[k], 0).add(" not found at any rate");
        node.statustext(MAV_SEVERITY_CRITICAL, t.c_str());
    }
    if (status_ == ServoBusStatus::WrongSettings) {
        node.statustext(MAV_SEVERITY_CRITICAL, "Servos: run aerohook servo setup");
    } else if (all_here) {  // every ID answers where it should: the set-up itself fails
        mav::TextBuf t;
        t.add("Servos answer at ").add_num(baud_, 0).add(" bps but set-up fails");
        node.statustext(MAV_SEVERITY_CRITICAL, t.c_str());
    }
}

// ------------------------------------------------------------------ pass-through
AH_FLASHMEM void ServoBus::pass_request(uint32_t now_us, mav::Node &node, bool armed)
{
    mav::SerialControlRequest &q = node.outputs_mut().serial;
    q.fresh = false;
    if (armed) {
        // at most one text a second: a tool retrying must not flood the radio
        if (!refused_once_ || due(now_us, refused_text_us_ + 1000000u)) {
            node.statustext(MAV_SEVERITY_WARNING, "Servo pass-through refused: armed");
            refused_text_us_ = now_us;
            refused_once_ = true;
        }
        return;
    }
    if (!(q.flags & SERIAL_CONTROL_FLAG_EXCLUSIVE)) {
        if (pass_) pass_leave(now_us, node);
        return;  // without exclusive access nothing goes on the bus the chain owns
    }
    last_request_us_ = now_us;
    if (!pass_) {
        pass_ = true;
        probe_.stop();
        chain_.stop();
        status_ = ServoBusStatus::Passthrough;
        node.statustext(MAV_SEVERITY_INFO, "Servo pass-through on (ESCs at minimum)");
    }
    pass_link_ = q.link;
    multi_ = (q.flags & SERIAL_CONTROL_FLAG_MULTI) != 0;
    pend_n_ = 0;
    bool ok = true;
    if (q.baudrate != 0 && q.baudrate != uart_.baud()) {
        hal::UartConfig uc;
        uc.baud = q.baudrate;
        uc.rs485_de_pin = de_pin_;
        ok = uart_.begin(uc);
        if (!ok) {
            mav::TextBuf t;
            t.add("Servo pass-through: ").add_num(q.baudrate, 0).add(" bps not possible");
            node.statustext(MAV_SEVERITY_WARNING, t.c_str());
        }
    }
    if (ok && q.count > 0) {
        uart_.discard_input();  // each request is a new transaction: stale bytes belong to nobody
        ok = uart_.write(q.data, q.count) == q.count;
    }
    if (q.flags & SERIAL_CONTROL_FLAG_RESPOND) {
        collecting_ = true;
        // the window opens when our bytes have left (10 bits each at the bus rate)
        const uint32_t tx_us = ok ? static_cast<uint32_t>(q.count) * uart_.byte_time_us() : 0u;
        collect_until_us_ = now_us + tx_us + (ok ? static_cast<uint32_t>(q.timeout_ms) * 1000u : 0u);
    }
}

void ServoBus::pass_collect(uint32_t now_us, mav::Node &node)
{
    const bool closed = due(now_us, collect_until_us_);
    while (pend_n_ < sizeof pend_) {
        const size_t n = uart_.read(pend_ + pend_n_, sizeof pend_ - pend_n_);
        if (n == 0) break;
        pend_n_ = static_cast<uint8_t>(pend_n_ + n);
        if (pend_n_ == sizeof pend_ && multi_ && node.serial_control_reply(pass_link_, pend_, pend_n_)) pend_n_ = 0;
    }
    if (!closed) return;
    if (node.serial_control_reply(pass_link_, pend_, pend_n_)) {
        pend_n_ = 0;
        collecting_ = false;
    }
}

void ServoBus::pass_leave(uint32_t now_us, mav::Node &node)
{
    pass_ = false;
    collecting_ = false;
    status_ = ServoBusStatus::Running;
    found_baud_ = 0;
    found_id_ = 0;
    reported_ = 0;
    next_probe_us_ = now_us;  // a set-up that still fails is reported afresh
    announce_ = true;         // one that works is announced
    node.statustext(MAV_SEVERITY_INFO, "Servo pass-through off");
    restart_chain(now_us);
}

}  // namespace ah::app
