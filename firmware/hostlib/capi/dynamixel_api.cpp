// dynamixel_api.cpp — extern "C" surface of the Dynamixel master for Python
// (host/aerohook/fw_dynamixel.py): packet builders, the status parser, the
// transaction layer and the XH430 chain, each on a SimUart the caller drives with
// simulated time. Contexts live in memory the caller provides (size from *_size()),
// so this file holds no state of its own.
#include "dynamixel_api.h"

#include <cstddef>
#include <new>

#include "app/vehicle_default.h"
#include "dynamixel/dxl_bus.h"
#include "dynamixel/dxl_protocol.h"
#include "dynamixel/xh430.h"
#include "dynamixel/xh430_chain.h"
#include "../hal/sim_uart.h"

using namespace ah;

namespace {

struct BusCtx {
    hostlib::SimUart uart;
    dxl::Bus bus{uart};
};
struct ChainCtx {
    hostlib::SimUart uart;
    dxl::Xh430Chain chain{uart};
};

BusCtx *bus_ctx(void *p) { return static_cast<BusCtx *>(p); }
ChainCtx *chain_ctx(void *p) { return static_cast<ChainCtx *>(p); }

}  // namespace

extern "C" {

// ---------------------------------------------------------------- framing
uint16_t ahdxl_crc16(const uint8_t *data, size_t n) { return dxl::crc16(0, data, n); }

size_t ahdxl_build_packet(uint8_t *out, size_t cap, uint8_t id, uint8_t inst, const uint8_t *params, size_t n)
{
    return dxl::build_packet(out, cap, id, inst, params, n);
}
size_t ahdxl_build_ping(uint8_t *out, size_t cap, uint8_t id) { return dxl::build_ping(out, cap, id); }
size_t ahdxl_build_read(uint8_t *out, size_t cap, uint8_t id, uint16_t addr, uint16_t len)
{
    return dxl::build_read(out, cap, id, addr, len);
}
size_t ahdxl_build_write(uint8_t *out, size_t cap, uint8_t id, uint16_t addr, const uint8_t *data, uint16_t len)
{
    return dxl::build_write(out, cap, id, addr, data, len);
}
size_t ahdxl_build_sync_read(uint8_t *out, size_t cap, uint16_t addr, uint16_t len, const uint8_t *ids, size_t n)
{
    return dxl::build_sync_read(out, cap, addr, len, ids, n);
}
size_t ahdxl_build_sync_write(uint8_t *out, size_t cap, uint16_t addr, uint16_t len, const uint8_t *ids,
                              const uint8_t *data, size_t n)
{
    return dxl::build_sync_write(out, cap, addr, len, ids, data, n);
}

// ---------------------------------------------------------------- parser
size_t ahdxl_parser_size(void) { return sizeof(dxl::StatusParser); }
void ahdxl_parser_init(void *mem, size_t max_params)
{
    auto *p = new (mem) dxl::StatusParser();
    p->set_max_params(max_params);
}
// Feeds bytes until a packet completes; *consumed = bytes used. Returns 1 with a
// packet ready (read it with ahdxl_parser_packet), else 0. Call again with n = 0 to
// drain packets still buffered.
int ahdxl_parser_feed(void *mem, const uint8_t *data, size_t n, size_t *consumed)
{
    auto *p = static_cast<dxl::StatusParser *>(mem);
    if (p->poll()) {
        *consumed = 0;
        return 1;
    }
    for (size_t k = 0; k < n; ++k) {
        p->push(data[k]);
        if (p->poll()) {
            *consumed = k + 1;
            return 1;
        }
    }
    *consumed = n;
    return 0;
}
// Returns the parameter count; id, error and up to cap parameters are written.
int ahdxl_parser_packet(const void *mem, uint8_t *id, uint8_t *error, uint8_t *params, size_t cap)
{
    const auto &pk = static_cast<const dxl::StatusParser *>(mem)->packet();
    *id = pk.id;
    *error = pk.error;
    for (size_t k = 0; k < pk.n_params && k < cap; ++k) params[k] = pk.params[k];
    return pk.n_params;
}
// packets, crc_errors, bad_frames, bytes_skipped
void ahdxl_parser_stats(const void *mem, uint32_t out[4])
{
    const auto &s = static_cast<const dxl::StatusParser *>(mem)->stats();
    out[0] = s.packets;
    out[1] = s.crc_errors;
    out[2] = s.bad_frames;
    out[3] = s.bytes_skipped;
}

// ---------------------------------------------------------------- conversions
double ahdxl_torque_from_current(double i, double k_m, double iota) { return dxl::xh430::torque_from_current(i, k_m, iota); }
double ahdxl_current_for_torque(double t, double k_m, double iota) { return dxl::xh430::current_for_torque(t, k_m, iota); }
int ahdxl_goal_current_raw(double i, uint16_t limit) { return dxl::xh430::goal_current_raw(i, limit); }

// The servo model compiled into the firmware (generated from params.toml): k_m, iota.
void ahdxl_vehicle_servo_model(double out[2])
{
    const dxl::ChainConfig cfg = config_from_default_vehicle<dxl::ChainConfig>();
    out[0] = cfg.k_m;
    out[1] = cfg.iota;
}

// ---------------------------------------------------------------- transactions
size_t ahdxl_bus_size(void) { return sizeof(BusCtx); }
int ahdxl_bus_init(void *mem, uint32_t baud, uint32_t return_delay_us, uint32_t margin_us, uint8_t retries)
{
    auto *c = new (mem) BusCtx();
    dxl::BusConfig cfg;
    cfg.return_delay_us = return_delay_us;
    cfg.margin_us = margin_us;
    cfg.retries = retries;
    c->bus.configure(cfg);
    hal::UartConfig uc;
    uc.baud = baud;
    return c->uart.begin(uc) ? 1 : 0;
}
int ahdxl_bus_ping(void *mem, uint8_t id, uint32_t now) { return bus_ctx(mem)->bus.start_ping(id, now); }
int ahdxl_bus_read(void *mem, uint8_t id, uint16_t addr, uint16_t len, uint32_t now)
{
    return bus_ctx(mem)->bus.start_read(id, addr, len, now);
}
int ahdxl_bus_write(void *mem, uint8_t id, uint16_t addr, const uint8_t *data, uint16_t len, uint32_t now)
{
    return bus_ctx(mem)->bus.start_write(id, addr, data, len, now);
}
int ahdxl_bus_sync_read(void *mem, uint16_t addr, uint16_t len, const uint8_t *ids, size_t n, uint32_t now)
{
    return bus_ctx(mem)->bus.start_sync_read(addr, len, ids, n, now);
}
int ahdxl_bus_sync_write(void *mem, uint16_t addr, uint16_t len, const uint8_t *ids, const uint8_t *data, size_t n,
                         uint32_t now)
{
    return bus_ctx(mem)->bus.start_sync_write(addr, len, ids, data, n, now);
}
// Advances the wire to now, then polls: 0 idle, 1 busy, 2 done, 3 timeout.
int ahdxl_bus_poll(void *mem, uint32_t now)
{
    BusCtx *c = bus_ctx(mem);
    c->uart.advance(now);
    return static_cast<int>(c->bus.poll(now));
}
void ahdxl_bus_acknowledge(void *mem) { bus_ctx(mem)->bus.acknowledge(); }
// Reply k: returns its data length, -1 if not received; id/error written.
int ahdxl_bus_reply(const void *mem, size_t k, uint8_t *id, uint8_t *error, uint8_t *data, size_t cap)
{
    const auto *c = static_cast<const BusCtx *>(mem);
    if (k >= c->bus.n_expected()) return -1;
    const dxl::Reply &r = c->bus.reply(k);
    if (!r.received) return -1;
    *id = r.id;
    *error = r.error;
    for (size_t j = 0; j < r.len && j < cap; ++j) data[j] = r.data[j];
    return r.len;
}
// transactions, completed, timeouts, retries, tx_overflow, unexpected, wrong_length,
// parser packets, crc_errors, bad_frames, bytes_skipped
void ahdxl_bus_stats(const void *mem, uint32_t out[11])
{
    const auto *c = static_cast<const BusCtx *>(mem);
    const dxl::BusStats &s = c->bus.stats();
    const dxl::ParserStats &p = c->bus.parser_stats();
    const uint32_t v[11] = {s.transactions, s.completed, s.timeouts, s.retries, s.tx_overflow, s.unexpected,
                            s.wrong_length, p.packets, p.crc_errors, p.bad_frames, p.bytes_skipped};
    for (int k = 0; k < 11; ++k) out[k] = v[k];
}
size_t ahdxl_bus_take_wire(void *mem, uint8_t *out, size_t cap) { return bus_ctx(mem)->uart.take_wire(out, cap); }
size_t ahdxl_bus_push_rx(void *mem, const uint8_t *data, size_t n, uint32_t start_us)
{
    return bus_ctx(mem)->uart.push_rx(data, n, start_us);
}
int ahdxl_bus_tx_complete(const void *mem) { return static_cast<const BusCtx *>(mem)->uart.tx_complete(); }

// ---------------------------------------------------------------- XH430 chain
size_t ahdxl_chain_size(void) { return sizeof(ChainCtx); }
// ids/zero_counts: n entries. Returns 1 if the UART accepted the baud rate and the
// set-up started.
int ahdxl_chain_init(void *mem, uint32_t baud, size_t n, const uint8_t *ids, const int32_t *zero_counts, double k_m,
                     double iota, uint32_t period_us, uint8_t return_delay_code, uint16_t current_limit_raw,
                     uint32_t command_timeout_us, uint32_t margin_us, uint8_t retries, uint32_t now)
{
    auto *c = new (mem) ChainCtx();
    hal::UartConfig uc;
    uc.baud = baud;
    c->uart.advance(now);
    if (!c->uart.begin(uc) || n == 0 || n > dxl::kMaxServos) return 0;
    dxl::ChainConfig cfg;
    cfg.n_servos = static_cast<uint8_t>(n);
    for (size_t k = 0; k < n; ++k) {
        cfg.ids[k] = ids[k];
        cfg.zero_counts[k] = zero_counts[k];
    }
    cfg.k_m = k_m;
    cfg.iota = iota;
    cfg.period_us = period_us;
    cfg.return_delay_code = return_delay_code;
    cfg.current_limit_raw = current_limit_raw;
    cfg.command_timeout_us = command_timeout_us;
    cfg.bus.margin_us = margin_us;
    cfg.bus.retries = retries;
    return c->chain.begin(cfg, now) ? 1 : 0;
}
void ahdxl_chain_step(void *mem, uint32_t now)
{
    ChainCtx *c = chain_ctx(mem);
    c->uart.advance(now);
    c->chain.step(now);
}
void ahdxl_chain_set_torque(void *mem, uint8_t k, double tau, uint32_t now) { chain_ctx(mem)->chain.set_torque(k, tau, now); }
// 0 setup, 1 running, 2 setup failed
int ahdxl_chain_phase(const void *mem) { return static_cast<int>(static_cast<const ChainCtx *>(mem)->chain.phase()); }
// position, velocity, current, torque, voltage, temperature (SI)
void ahdxl_chain_joint(const void *mem, uint8_t k, double out[6])
{
    const dxl::JointState &j = static_cast<const ChainCtx *>(mem)->chain.joint(k);
    out[0] = j.position_rad;
    out[1] = j.velocity_rad_s;
    out[2] = j.current_a;
    out[3] = j.torque_nm;
    out[4] = j.voltage_v;
    out[5] = j.temperature_c;
}
// raw position, raw velocity, raw current, error, hardware error, stamp, good, missed,
// consecutive missed, healthy, goal current raw, model number
void ahdxl_chain_joint_raw(const void *mem, uint8_t k, int64_t out[12])
{
    const auto &ch = static_cast<const ChainCtx *>(mem)->chain;
    const dxl::JointState &j = ch.joint(k);
    const int64_t v[12] = {j.raw_position, j.raw_velocity, j.raw_current, j.error, j.hardware_error, j.stamp_us,
                           j.good, j.missed, j.consecutive_missed, j.healthy ? 1 : 0, ch.goal_raw(k),
                           ch.model_number(k)};
    for (int i = 0; i < 12; ++i) out[i] = v[i];
}
// cycles, overruns, then the 11 bus/parser counters of ahdxl_bus_stats
void ahdxl_chain_stats(const void *mem, uint32_t out[13])
{
    const auto &ch = static_cast<const ChainCtx *>(mem)->chain;
    const dxl::BusStats &s = ch.bus().stats();
    const dxl::ParserStats &p = ch.bus().parser_stats();
    const uint32_t v[13] = {ch.cycles(), ch.overruns(), s.transactions, s.completed, s.timeouts, s.retries,
                            s.tx_overflow, s.unexpected, s.wrong_length, p.packets, p.crc_errors, p.bad_frames,
                            p.bytes_skipped};
    for (int k = 0; k < 13; ++k) out[k] = v[k];
}
size_t ahdxl_chain_take_wire(void *mem, uint8_t *out, size_t cap) { return chain_ctx(mem)->uart.take_wire(out, cap); }
size_t ahdxl_chain_push_rx(void *mem, const uint8_t *data, size_t n, uint32_t start_us)
{
    return chain_ctx(mem)->uart.push_rx(data, n, start_us);
}

}  // extern "C"
