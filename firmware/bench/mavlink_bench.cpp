// mavlink_bench.cpp — CPU cost of the firmware's MAVLink layer on the Cortex-M7 under
// qemu (`make mavlink-bench`, instructions via -icount): an idle main-loop pass, a
// pass that sends the radio's telemetry burst, receiving one COMMAND_LONG (+ ACK),
// receiving one signed COMMAND_LONG (SHA-256 check), and the whole parameter list on
// USB. Prints figures, never gates. Links are RAM buffers; their cost is counted in.
#include <cstdio>
#include <cstring>

#include "mavlink/node.h"

extern "C" unsigned long long ah_test_counter(void);
extern "C" const char *ah_test_counter_unit(void);

using namespace ah;

namespace {

struct RamLink final : comm::ByteLink {
    uint8_t rx[512];
    size_t rx_n = 0, rx_pos = 0;
    size_t tx_n = 0;
    size_t read(uint8_t *buf, size_t n) override
    {
        const size_t k = rx_n - rx_pos < n ? rx_n - rx_pos : n;
        std::memcpy(buf, rx + rx_pos, k);
        rx_pos += k;
        return k;
    }
    size_t write(const uint8_t *, size_t n) override
    {
        tx_n += n;
        return n;
    }
    size_t tx_space() const override { return 1024; }
    void put(const uint8_t *d, size_t n)
    {
        std::memcpy(rx, d, n);
        rx_n = n;
        rx_pos = 0;
    }
};

struct NoStorage final : mav::Storage {
    uint8_t b[1080] = {};
    size_t size() const override { return sizeof b; }
    bool read(size_t o, uint8_t *d, size_t n) override
    {
        std::memcpy(d, b + o, n);
        return true;
    }
    bool write(size_t o, const uint8_t *d, size_t n) override
    {
        std::memcpy(b + o, d, n);
        return true;
    }
};

RamLink g_radio, g_usb;
NoStorage g_store;
mav::Node g_node;
mav::VehicleInputs g_in;

unsigned long long measure_update(uint32_t t)
{
    const unsigned long long c0 = ah_test_counter();
    g_node.update(t, g_in);
    return ah_test_counter() - c0;
}

}  // namespace

int main()
{
    g_in.sensors.present = g_in.sensors.enabled = g_in.sensors.healthy = 3;
    g_in.estimator.converged = true;
    g_in.battery.valid = true;
    g_in.battery.voltage_v = 16;
    g_node.init(&g_store, mav::NodeConfig(), 0);
    g_node.add_link(&g_radio, mav::LinkKind::Radio, 0, 0);
    g_node.add_link(&g_usb, mav::LinkKind::Usb, 1, 0);
    uint32_t t = 0;
    for (int k = 0; k < 3000; ++k) g_node.update(t += 1000, g_in);  // settle (3 s)
    // idle pass: find the cheapest of 200 passes (no stream due on either link)
    unsigned long long idle = ~0ull, burst = 0;
    for (int k = 0; k < 200; ++k) {
        const size_t before = g_radio.tx_n + g_usb.tx_n;
        const unsigned long long c = measure_update(t += 1000);
        if (g_radio.tx_n + g_usb.tx_n == before && c < idle) idle = c;
    }
    // the costliest pass of one second: telemetry bursts on both links
    for (int k = 0; k < 1000; ++k) {
        const unsigned long long c = measure_update(t += 1000);
        if (c > burst) burst = c;
    }
    // one COMMAND_LONG (DO_SET_MODE) received on the radio and acknowledged
    mavlink_message_t m;
    uint8_t buf[MAVLINK_MAX_PACKET_LEN];
    mavlink_msg_command_long_pack_chan(255, 190, 3, &m, 1, 1, MAV_CMD_DO_SET_MODE, 0, 1, 0, 0, 0, 0, 0, 0);
    g_radio.put(buf, mavlink_msg_to_send_buffer(buf, &m));
    const unsigned long long cmd = measure_update(t += 1000) - idle;
    // signing on: key over USB, SIGN_RADIO = 1, then a signed COMMAND_LONG on the radio
    uint8_t key[32];
    for (int k = 0; k < 32; ++k) key[k] = static_cast<uint8_t>(k);
    mavlink_msg_setup_signing_pack_chan(255, 190, 3, &m, 1, 1, key, 0);
    g_usb.put(buf, mavlink_msg_to_send_buffer(buf, &m));
    g_node.update(t += 1000, g_in);
    char id[16] = "SIGN_RADIO";
    const uint32_t one = 1;
    float wire;
    std::memcpy(&wire, &one, 4);
    mavlink_msg_param_set_pack_chan(255, 190, 3, &m, 1, 1, id, wire, MAV_PARAM_TYPE_UINT8);
    g_usb.put(buf, mavlink_msg_to_send_buffer(buf, &m));
    for (int k = 0; k < 100; ++k) g_node.update(t += 1000, g_in);
    static mavlink_signing_t s;
    static mavlink_signing_streams_t streams;
    std::memcpy(s.secret_key, key, 32);
    s.flags = MAVLINK_SIGNING_FLAG_SIGN_OUTGOING;
    s.timestamp = 1000;
    m_mavlink_status[3].signing = &s;
    m_mavlink_status[3].signing_streams = &streams;
    mavlink_msg_command_long_pack_chan(255, 190, 3, &m, 1, 1, MAV_CMD_DO_SET_MODE, 0, 1, 0, 0, 0, 0, 0, 0);
    g_radio.put(buf, mavlink_msg_to_send_buffer(buf, &m));
    const uint32_t before = g_node.counters(0).rx_frames;
    const unsigned long long signed_cmd = measure_update(t += 1000) - idle;
    const bool accepted = g_node.counters(0).rx_frames == before + 1 && g_node.signing_enforced(0);
    // the whole parameter list on USB in one pass
    mavlink_msg_param_request_list_pack_chan(255, 190, 3, &m, 1, 1);
    m_mavlink_status[3].signing = nullptr;
    g_usb.put(buf, mavlink_msg_to_send_buffer(buf, &m));
    const unsigned long long list = measure_update(t += 1000) - idle;

    const char *u = ah_test_counter_unit();
    std::printf("mavlink on the Cortex-M7 (%s): idle pass %llu, busiest telemetry pass %llu\n", u, idle, burst);
    std::printf("  COMMAND_LONG in + ACK out %llu, signed COMMAND_LONG in (SHA-256) + signed ACK %llu (accepted: %s)\n",
                cmd, signed_cmd, accepted ? "yes" : "NO");
    std::printf("  PARAM_REQUEST_LIST -> %d PARAM_VALUE on USB %llu; sizeof(Node) %u bytes\n", AH_PARAM_COUNT, list,
                static_cast<unsigned>(sizeof(mav::Node)));
    return 0;
}
