// node.cpp — see node.h. Set-up (links, line rates) and the main pass; the
// services are in their own files: node_rx.cpp (receive and dispatch),
// node_param_service.cpp (PARAM_SET), node_commands.cpp (COMMAND_LONG/INT, arming),
// node_telemetry.cpp (stream scheduler), node_tx.cpp (queued replies),
// node_signing.cpp, node_failsafe.cpp and gcs_*.cpp.
#include "mavlink/node.h"

#include <cstring>

#include "mavlink/node_internal.h"
#include "hal/flashmem.h"

namespace ah::mav {

namespace {

constexpr uint32_t kTimestampSaveUs = 60000000;   // persist the signing timestamp once a minute

}  // namespace

AH_FLASHMEM ParamLoadResult Node::init(Storage *storage, const NodeConfig &cfg, uint32_t now_us)
{
    storage_ = storage;
    cfg_ = cfg;
    const ParamLoadResult r = params_.load(storage);
    ++params_gen_;  // loaded or defaults: either way new values for the consumers
    sysid_ = static_cast<uint8_t>(params_.i(AH_PARAM_SYSID_THISMAV));
    n_links_ = 0;
    std::memset(&streams_, 0, sizeof streams_);
    out_ = CommandOutputs();
    fs_ = FailsafeState();
    fs_land_latched_ = false;
    gcs_seen_ = false;
    cam_seen_ = false;
    now_us_ = boot_us_ = ts_saved_us_ = now_us;
    return r;
}

int Node::add_link(comm::ByteLink *io, LinkKind kind, uint8_t chan, uint32_t now_us)
{
    if (io == nullptr || n_links_ >= kMaxLinks || chan >= MAVLINK_COMM_NUM_BUFFERS) return -1;
    for (int k = 0; k < n_links_; ++k) {
        if (links_[k].chan == chan) return -1;
    }
    Link &l = links_[n_links_];
    l = Link();
    l.io = io;
    l.kind = kind;
    l.chan = chan;
    std::memset(&m_mavlink_status[chan], 0, sizeof m_mavlink_status[chan]);
    std::memset(&m_mavlink_buffer[chan], 0, sizeof m_mavlink_buffer[chan]);
    m_mavlink_status[chan].signing_streams = &streams_;
    l.signing.link_id = chan;
    l.signing.accept_unsigned_callback = accept_unsigned;
    l.signing.timestamp = params_.sign_timestamp();
    configure_line(l);
    configure_rates(l);
    l.budget.reset(now_us);
    for (int s = 0; s < kStreamCount; ++s) l.next_due_us[s] = now_us + 1000u * static_cast<uint32_t>(s);
    l.hb_last_us = now_us;
    configure_signing(l);
    return n_links_++;
}

AH_FLASHMEM void Node::configure_line(Link &l)
{
    l.line_change_due_us = 0;
    int idx = -1;
    if (l.kind == LinkKind::Radio) idx = AH_PARAM_RADIO_BAUD;
    if (l.kind == LinkKind::Companion) idx = AH_PARAM_COMP_BAUD;
    if (idx < 0) return;
    const uint32_t want = static_cast<uint32_t>(params_.i(idx));
    if (l.io->baud() != want && !l.io->set_baud(want)) {
        l.io->set_baud(static_cast<uint32_t>(Params::def(idx).def));  // a rate the UART can make
    }
}

void Node::update(uint32_t now_us, const VehicleInputs &in)
{
    const uint32_t dt = now_us - now_us_;
    now_us_ = now_us;
    in_ = &in;
    // the signing clock runs with local time (10 us units) and never goes back
    uint64_t ts = params_.sign_timestamp() + dt / 10u;
    for (int k = 0; k < n_links_; ++k) {
        if (links_[k].signing.timestamp > ts) ts = links_[k].signing.timestamp;
    }
    params_.set_sign_timestamp(ts);
    for (int k = 0; k < n_links_; ++k) links_[k].signing.timestamp = ts;

    for (int k = 0; k < n_links_; ++k) poll_rx(links_[k], now_us);
    run_failsafe(now_us);
    gcs_update(now_us);

    bool any_signing = false;
    for (int k = 0; k < n_links_; ++k) any_signing = any_signing || links_[k].signing_on;
    if (any_signing && now_us - ts_saved_us_ >= kTimestampSaveUs) {
        ts_saved_us_ = now_us;
        (void)params_.save(storage_);
    }
    for (int k = 0; k < n_links_; ++k) {
        service_tx(links_[k], now_us);
        Link &l = links_[k];
        if (l.line_change_due_us != 0 && static_cast<int32_t>(now_us - l.line_change_due_us) >= 0) configure_line(l);
    }
    in_ = nullptr;
}

bool Node::serial_control_reply(int link, const uint8_t *data, uint8_t n)
{
    if (link < 0 || link >= n_links_ || n > sizeof links_[link].serial_data) return false;
    Link &l = links_[link];
    if (l.serial_pending) return false;
    std::memcpy(l.serial_data, data, n);
    l.serial_n = n;
    l.serial_pending = true;
    return true;
}

void Node::report_mission(const MissionStatus &s)
{
    mission_status_ = s;
    for (int k = 0; k < n_links_; ++k) links_[k].mission_pending = true;
}

}  // namespace ah::mav
