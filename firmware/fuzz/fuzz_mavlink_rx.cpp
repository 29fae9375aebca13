// fuzz_mavlink_rx.cpp — receive-path robustness of the firmware's MAVLink layer,
// built with ASan/UBSan (`make fuzz-mavlink`, run by tests/test_mavlink_fuzz.py).
//
// A whole Node (parser, signing policy, every message handler) is fed
//   1. random bytes (1,000,000 by default), unsigned and with signing enforced;
//   2. valid frames cut short, then good frames;
//   3. valid frames with one bit flipped, then good frames;
//   4. frames with a valid CRC but random payloads for every message id the node
//      handles (NaN, huge, negative values reach the decoders).
// Every accepted frame is re-checked here with an independent CRC-16/MCRF4XX over
// its header and payload + CRC_EXTRA; after each damaged frame the good frames that
// follow must be accepted again within one maximum frame length (280 bytes).
// usage: fuzz_mavlink_rx [random_bytes] [seed]; prints a summary, exit 0 = pass;
// FUZZ_DEBUG=1 in the environment dumps every trial that lost a good frame.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "mavlink/node.h"

using namespace ah;

namespace {

struct Rng {
    uint64_t s;
    uint64_t next()
    {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        return s;
    }
    uint32_t below(uint32_t n) { return static_cast<uint32_t>(next() % n); }
};

struct FeedLink final : comm::ByteLink {
    const uint8_t *data = nullptr;
    size_t n = 0, pos = 0;
    size_t read(uint8_t *buf, size_t cap) override
    {
        const size_t k = (n - pos) < cap ? (n - pos) : cap;
        if (k == 0) return 0;
        std::memcpy(buf, data + pos, k);
        pos += k;
        return k;
    }
    size_t write(const uint8_t *, size_t len) override { return len; }  // transmit side discarded
    size_t tx_space() const override { return 4096; }
};

struct RamStorage final : mav::Storage {
    uint8_t b[1080] = {};
    size_t size() const override { return sizeof b; }
    bool read(size_t o, uint8_t *d, size_t k) override
    {
        std::memcpy(d, b + o, k);
        return true;
    }
    bool write(size_t o, const uint8_t *d, size_t k) override
    {
        std::memcpy(b + o, d, k);
        return true;
    }
};

uint16_t crc_x25(const uint8_t *p, size_t n, uint16_t crc)
{
    for (size_t k = 0; k < n; ++k) {
        uint8_t t = static_cast<uint8_t>(p[k] ^ (crc & 0xFF));
        t ^= static_cast<uint8_t>(t << 4);
        crc = static_cast<uint16_t>((crc >> 8) ^ (t << 8) ^ (t << 3) ^ (t >> 4));
    }
    return crc;
}

int g_fail = 0;
uint64_t g_accepted = 0;
uint32_t g_marker_base = 0;  // markers (HEARTBEAT.custom_mode) of the current resync batch
bool g_seen[64];
uint64_t g_other = 0;  // accepted frames that are not markers (a chance-valid CRC in garbage)

void fail(const char *what)
{
    std::printf("FAIL: %s\n", what);
    ++g_fail;
}

void observe(void *, int, const mavlink_message_t &m)
{
    ++g_accepted;
    const mavlink_msg_entry_t *e = mavlink_get_msg_entry(m.msgid);
    if (e == nullptr) {
        fail("accepted a frame with an unknown message id");
        return;
    }
    uint8_t hdr[9];
    size_t hn;
    if (m.magic == MAVLINK_STX) {
        const uint8_t h[9] = {m.len, m.incompat_flags, m.compat_flags, m.seq, m.sysid, m.compid,
                              static_cast<uint8_t>(m.msgid), static_cast<uint8_t>(m.msgid >> 8),
                              static_cast<uint8_t>(m.msgid >> 16)};
        std::memcpy(hdr, h, 9);
        hn = 9;
    } else {
        const uint8_t h[5] = {m.len, m.seq, m.sysid, m.compid, static_cast<uint8_t>(m.msgid)};
        std::memcpy(hdr, h, 5);
        hn = 5;
    }
    uint16_t crc = crc_x25(hdr, hn, 0xFFFF);
    crc = crc_x25(reinterpret_cast<const uint8_t *>(m.payload64), m.len, crc);
    crc = crc_x25(&e->crc_extra, 1, crc);
    if ((m.ck[0] | (m.ck[1] << 8)) != crc) fail("accepted a frame whose CRC does not match");
    if (m.msgid == MAVLINK_MSG_ID_HEARTBEAT && m.sysid == 200 && m.compid == 190 && m.len >= 4) {
        const uint32_t k = mavlink_msg_heartbeat_get_custom_mode(&m) - g_marker_base;
        if (k < 64) {
            g_seen[k] = true;
            return;
        }
    }
    ++g_other;
}

struct Harness {
    RamStorage storage;
    FeedLink radio, usb;
    mav::Node node;
    mav::VehicleInputs in;
    uint32_t t = 0;
    uint8_t gcs_seq = 0;
    uint64_t sign_ts = 1;
    bool sign = false;
    uint8_t key[32];

    void boot(bool signing)
    {
        node.init(&storage, mav::NodeConfig(), t);
        node.add_link(&radio, mav::LinkKind::Radio, 0, t);
        node.add_link(&usb, mav::LinkKind::Usb, 1, t);
        node.set_rx_observer(observe, nullptr);
        in.sensors.present = in.sensors.enabled = in.sensors.healthy = 3;
        in.estimator.converged = true;
        in.battery.valid = true;
        in.battery.voltage_v = 16;
        sign = signing;
        if (signing) {
            for (int k = 0; k < 32; ++k) key[k] = static_cast<uint8_t>(k * 7 + 1);
            mavlink_message_t m;
            uint8_t buf[MAVLINK_MAX_PACKET_LEN];
            mavlink_msg_setup_signing_pack_chan(255, 190, 3, &m, 1, 1, key, 0);
            size_t n = mavlink_msg_to_send_buffer(buf, &m);
            feed(usb, buf, n);
            char id[16] = "SIGN_RADIO";
            const uint32_t one = 1;
            float wire;
            std::memcpy(&wire, &one, 4);  // integers travel byte-wise
            mavlink_msg_param_set_pack_chan(255, 190, 3, &m, 1, 1, id, wire, MAV_PARAM_TYPE_UINT8);
            n = mavlink_msg_to_send_buffer(buf, &m);
            feed(usb, buf, n);
            if (!node.signing_enforced(0)) fail("could not enable signing for the signed phase");
        }
    }
    void feed(FeedLink &l, const uint8_t *d, size_t n)
    {
        l.data = d;
        l.n = n;
        l.pos = 0;
        while (l.pos < l.n) {  // the node reads at most 512 bytes per pass
            t += 1000;
            node.update(t, in);
        }
    }
    // a frame from the GCS (sysid 200), signed on the GCS's channel 3 when signing is on
    size_t good_frame(uint8_t *buf, uint32_t marker)
    {
        mavlink_message_t m;
        mavlink_status_t *st = &m_mavlink_status[3];
        static mavlink_signing_t s;
        static mavlink_signing_streams_t streams;
        if (sign) {
            std::memcpy(s.secret_key, key, 32);
            s.flags = MAVLINK_SIGNING_FLAG_SIGN_OUTGOING;
            s.link_id = 9;
            if (s.timestamp < sign_ts) s.timestamp = sign_ts;
            st->signing = &s;
            st->signing_streams = &streams;
        } else {
            st->signing = nullptr;
        }
        mavlink_msg_heartbeat_pack_chan(200, 190, 3, &m, MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID, 0, marker, 0);
        return mavlink_msg_to_send_buffer(buf, &m);
    }
    size_t command_frame(uint8_t *buf, Rng &r)
    {
        mavlink_message_t m;
        const float p = static_cast<float>(r.below(1000)) * 0.01f;
        mavlink_msg_command_long_pack_chan(200, 190, 3, &m, 1, 1, MAV_CMD_DO_SET_MODE, 0, 1, p, p, p, p, p, p);
        return mavlink_msg_to_send_buffer(buf, &m);
    }
    // after damage: a batch of good frames longer than one maximal frame; returns how
    // many of them were never accepted
    int resync(uint32_t &marker, bool *explained = nullptr)
    {
        const uint64_t other0 = g_other;
        constexpr int kBatch = 16;  // 16 x 21 bytes > 280
        uint8_t buf[MAVLINK_MAX_PACKET_LEN * kBatch];
        size_t n = 0;
        g_marker_base = marker + 1;
        std::memset(g_seen, 0, sizeof g_seen);
        for (int k = 0; k < kBatch; ++k) n += good_frame(buf + n, ++marker);
        feed(radio, buf, n);
        int lost = 0;
        for (int k = 0; k < kBatch; ++k) lost += g_seen[k] ? 0 : 1;
        if (std::getenv("FUZZ_DEBUG") && lost) {
            for (int k = 0; k < kBatch; ++k) std::printf("%d", g_seen[k] ? 1 : 0);
            std::printf(" badsig %u badcrc %u\n", node.counters(0).rx_bad_signature, node.counters(0).rx_bad_crc);
        }
        if (lost == kBatch) fail("no resynchronisation within 16 good frames");
        // the only excuse for a lost frame: garbage that completed a frame with a
        // valid CRC by chance (1 in 65536) and swallowed it
        if (explained != nullptr) *explained = g_other != other0;
        return lost;
    }
};

struct Tally {
    int trials = 0, with_loss = 0, unexplained = 0, worst = 0;
    void add(Harness &h, uint32_t &marker)
    {
        bool explained = false;
        const int lost = h.resync(marker, &explained);
        ++trials;
        with_loss += lost > 0;
        unexplained += (lost > 0 && !explained);
        worst = lost > worst ? lost : worst;
    }
};

void run_phase(Harness &h, Rng &r, size_t random_bytes, bool signing)
{
    h.boot(signing);
    uint32_t marker = signing ? 1000000 : 0;
    Tally after_random, after_cut, after_flip;
    // 1. random bytes in chunks of random size, a good batch after every 64 kB
    static uint8_t chunk[4096];
    size_t left = random_bytes, since = 0;
    while (left > 0) {
        const uint32_t most = static_cast<uint32_t>(sizeof chunk < left ? sizeof chunk : left);
        const size_t n = 1 + r.below(most);
        for (size_t k = 0; k < n; ++k) chunk[k] = static_cast<uint8_t>(r.next());
        h.feed(h.radio, chunk, n);
        left -= n;
        since += n;
        if (since >= 65536 || left == 0) {
            after_random.add(h, marker);
            since = 0;
        }
    }
    // 2. truncated frames
    uint8_t buf[MAVLINK_MAX_PACKET_LEN];
    for (int trial = 0; trial < 2000; ++trial) {
        const size_t n = h.command_frame(buf, r);
        const size_t cut = 1 + r.below(static_cast<uint32_t>(n - 1));
        h.feed(h.radio, buf, cut);
        const int before_loss = after_cut.with_loss;
        after_cut.add(h, marker);
        if (std::getenv("FUZZ_DEBUG") && after_cut.with_loss != before_loss) {
            std::printf("loss: frame %zu bytes cut at %zu:", n, cut);
            for (size_t k = 0; k < n; ++k) std::printf(" %02X", buf[k]);
            std::printf("\n");
        }
    }
    // 3. one bit flipped: past the length byte a CRC-16 catches every single-bit error
    for (int trial = 0; trial < 2000; ++trial) {
        const size_t n = h.command_frame(buf, r);
        const uint32_t bit = r.below(static_cast<uint32_t>(n * 8));
        buf[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
        const uint64_t a0 = g_accepted;
        h.feed(h.radio, buf, n);
        if (bit / 8 >= 2 && g_accepted != a0) fail("accepted a frame with a flipped bit");
        after_flip.add(h, marker);
    }
    // 4. valid CRC, random payloads, for the ids the node handles (key and signing
    //    switch stay untouched on USB so the signed phase keeps its key)
    static const uint32_t ids[] = {
        MAVLINK_MSG_ID_HEARTBEAT, MAVLINK_MSG_ID_PARAM_REQUEST_LIST, MAVLINK_MSG_ID_PARAM_REQUEST_READ,
        MAVLINK_MSG_ID_PARAM_SET, MAVLINK_MSG_ID_COMMAND_LONG, MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED,
        MAVLINK_MSG_ID_VISION_POSITION_ESTIMATE, MAVLINK_MSG_ID_SETUP_SIGNING, MAVLINK_MSG_ID_AH_JOINT_TARGET,
        MAVLINK_MSG_ID_HIL_SENSOR, MAVLINK_MSG_ID_AH_HIL_JOINT_SENSOR};
    for (int trial = 0; trial < 20000; ++trial) {
        const uint32_t id = ids[r.below(sizeof ids / sizeof ids[0])];
        const bool to_usb = r.below(2) && id != MAVLINK_MSG_ID_SETUP_SIGNING && id != MAVLINK_MSG_ID_PARAM_SET;
        const mavlink_msg_entry_t *e = mavlink_get_msg_entry(id);
        mavlink_message_t m;
        std::memset(&m, 0, sizeof m);
        m.msgid = id;
        uint8_t *pl = reinterpret_cast<uint8_t *>(m.payload64);
        for (int k = 0; k < e->max_msg_len; ++k) pl[k] = static_cast<uint8_t>(r.next());
        if (r.below(2) == 0 && e->target_system_ofs < e->max_msg_len) pl[e->target_system_ofs] = 1;  // aim at us
        mavlink_status_t *st = &m_mavlink_status[3];
        st->signing = nullptr;
        mavlink_finalize_message_buffer(&m, 200, 190, st, e->min_msg_len, e->max_msg_len, e->crc_extra);
        const size_t n = mavlink_msg_to_send_buffer(buf, &m);
        h.feed(to_usb ? h.usb : h.radio, buf, n);
    }
    after_random.add(h, marker);
    const Tally *all[3] = {&after_random, &after_cut, &after_flip};
    const char *names[3] = {"random bytes", "truncated frames", "bit flips"};
    for (int k = 0; k < 3; ++k) {
        std::printf("phase %s, after %s: %d trials, %d with a good frame lost (worst %d of 16), %d unexplained\n",
                    signing ? "signed" : "unsigned", names[k], all[k]->trials, all[k]->with_loss, all[k]->worst,
                    all[k]->unexplained);
        if (all[k]->unexplained != 0) fail("a good frame was lost without a chance-valid frame to explain it");
        // a frame can only be lost when garbage happens to complete a frame with a valid
        // CRC (chance 1 in 65536 per candidate), which then swallows what follows
        if (all[k]->with_loss * 100 > all[k]->trials) fail("good frames lost after damage in more than 1 % of trials");
        if (all[k]->worst > 14) fail("more than one maximal frame of good frames lost");
    }
    std::printf("phase %s: radio rx %u good, %u bad CRC, %u bad signature, %u refused\n", signing ? "signed" : "unsigned",
                h.node.counters(0).rx_frames, h.node.counters(0).rx_bad_crc, h.node.counters(0).rx_bad_signature,
                h.node.counters(0).rx_refused);
}

}  // namespace

int main(int argc, char **argv)
{
    const size_t random_bytes = argc > 1 ? static_cast<size_t>(std::strtoull(argv[1], nullptr, 10)) : 1000000u;
    const uint64_t seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 0x9E3779B97F4A7C15ull;
    const uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
    if (crc_x25(check, 9, 0xFFFF) != 0x6F91) fail("CRC-16/MCRF4XX self-check (MAVLink serialization, CRC check value 0x6F91)");
    Rng r{seed | 1};
    static Harness h;
    run_phase(h, r, random_bytes, false);
    static Harness hs;
    run_phase(hs, r, random_bytes / 2, true);
    std::printf("fuzz_mavlink_rx: %llu frames accepted and re-checked, %d failures\n",
                static_cast<unsigned long long>(g_accepted), g_fail);
    return g_fail == 0 ? 0 : 1;
}
