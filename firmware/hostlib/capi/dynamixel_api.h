/* dynamixel_api.h — extern "C" surface of the Dynamixel master (dynamixel_api.cpp) in
 * the firmware host library (libah_fw.so): packet builders, the status parser, the
 * transaction layer and the XH430 chain, each on a SimUart the caller drives with
 * simulated time. Contexts live in memory the caller provides (size from *_size()).
 * host/aerohook/fw_dynamixel.py reads this header itself (aerohook.fwlib.header_cdef):
 * keep it plain C (no macros, no inline functions). */
#pragma once

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* framing: each builder returns the packet length, 0 when it does not fit cap */
uint16_t ahdxl_crc16(const uint8_t *data, size_t n);
size_t ahdxl_build_packet(uint8_t *out, size_t cap, uint8_t id, uint8_t inst, const uint8_t *params, size_t n);
size_t ahdxl_build_ping(uint8_t *out, size_t cap, uint8_t id);
size_t ahdxl_build_read(uint8_t *out, size_t cap, uint8_t id, uint16_t addr, uint16_t len);
size_t ahdxl_build_write(uint8_t *out, size_t cap, uint8_t id, uint16_t addr, const uint8_t *data, uint16_t len);
size_t ahdxl_build_sync_read(uint8_t *out, size_t cap, uint16_t addr, uint16_t len, const uint8_t *ids, size_t n);
size_t ahdxl_build_sync_write(uint8_t *out, size_t cap, uint16_t addr, uint16_t len, const uint8_t *ids,
                              const uint8_t *data, size_t n);

/* status parser. feed: bytes until a packet completes, *consumed = bytes used; 1 with a
 * packet ready (ahdxl_parser_packet), else 0; n = 0 drains packets still buffered.
 * packet: returns the parameter count; id, error and up to cap parameters written.
 * stats: packets, crc_errors, bad_frames, bytes_skipped */
size_t ahdxl_parser_size(void);
void ahdxl_parser_init(void *mem, size_t max_params);
int ahdxl_parser_feed(void *mem, const uint8_t *data, size_t n, size_t *consumed);
int ahdxl_parser_packet(const void *mem, uint8_t *id, uint8_t *error, uint8_t *params, size_t cap);
void ahdxl_parser_stats(const void *mem, uint32_t out[4]);

/* XH430 conversions; the servo model compiled into the firmware (from params.toml):
 * out[0] = k_m, out[1] = iota */
double ahdxl_torque_from_current(double i, double k_m, double iota);
double ahdxl_current_for_torque(double t, double k_m, double iota);
int ahdxl_goal_current_raw(double i, uint16_t limit);
void ahdxl_vehicle_servo_model(double out[2]);

/* transactions. poll advances the wire to now: 0 idle, 1 busy, 2 done, 3 timeout.
 * reply k: its data length, -1 if not received; id/error written.
 * stats: transactions, completed, timeouts, retries, tx_overflow, unexpected,
 * wrong_length, parser packets, crc_errors, bad_frames, bytes_skipped */
size_t ahdxl_bus_size(void);
int ahdxl_bus_init(void *mem, uint32_t baud, uint32_t return_delay_us, uint32_t margin_us, uint8_t retries);
int ahdxl_bus_ping(void *mem, uint8_t id, uint32_t now);
int ahdxl_bus_read(void *mem, uint8_t id, uint16_t addr, uint16_t len, uint32_t now);
int ahdxl_bus_write(void *mem, uint8_t id, uint16_t addr, const uint8_t *data, uint16_t len, uint32_t now);
int ahdxl_bus_sync_read(void *mem, uint16_t addr, uint16_t len, const uint8_t *ids, size_t n, uint32_t now);
int ahdxl_bus_sync_write(void *mem, uint16_t addr, uint16_t len, const uint8_t *ids, const uint8_t *data, size_t n,
                         uint32_t now);
int ahdxl_bus_poll(void *mem, uint32_t now);
void ahdxl_bus_acknowledge(void *mem);
int ahdxl_bus_reply(const void *mem, size_t k, uint8_t *id, uint8_t *error, uint8_t *data, size_t cap);
void ahdxl_bus_stats(const void *mem, uint32_t out[11]);
size_t ahdxl_bus_take_wire(void *mem, uint8_t *out, size_t cap);
size_t ahdxl_bus_push_rx(void *mem, const uint8_t *data, size_t n, uint32_t start_us);
int ahdxl_bus_tx_complete(const void *mem);

/* XH430 chain. init: ids/zero_counts hold n entries; 1 if the UART accepted the baud
 * rate and the set-up started. phase: 0 setup, 1 running, 2 setup failed.
 * joint: position, velocity, current, torque, voltage, temperature (SI).
 * joint_raw: raw position, raw velocity, raw current, error, hardware error, stamp,
 * good, missed, consecutive missed, healthy, goal current raw, model number.
 * stats: cycles, overruns, then the 11 counters of ahdxl_bus_stats */
size_t ahdxl_chain_size(void);
int ahdxl_chain_init(void *mem, uint32_t baud, size_t n, const uint8_t *ids, const int32_t *zero_counts, double k_m,
                     double iota, uint32_t period_us, uint8_t return_delay_code, uint16_t current_limit_raw,
                     uint32_t command_timeout_us, uint32_t margin_us, uint8_t retries, uint32_t now);
void ahdxl_chain_step(void *mem, uint32_t now);
void ahdxl_chain_set_torque(void *mem, uint8_t k, double tau, uint32_t now);
int ahdxl_chain_phase(const void *mem);
void ahdxl_chain_joint(const void *mem, uint8_t k, double out[6]);
void ahdxl_chain_joint_raw(const void *mem, uint8_t k, int64_t out[12]);
void ahdxl_chain_stats(const void *mem, uint32_t out[13]);
size_t ahdxl_chain_take_wire(void *mem, uint8_t *out, size_t cap);
size_t ahdxl_chain_push_rx(void *mem, const uint8_t *data, size_t n, uint32_t start_us);

#ifdef __cplusplus
}
#endif
