// sitl_main.cpp — the firmware built for the host (SITL). Host-only code: POSIX
// sockets, stdio and argument parsing live here and in firmware/sitl/, never in
// firmware/src.
//
// usage: aerohook_sitl [seconds] [--duration S] [--speed X] [--port P] [--link radio|usb]
//                      [--baud B] [--fifo N] [--out HOST:PORT] [--usb-port Q]
//                      [--params FILE] [--tlog FILE] [--stats FILE]
//   --duration S  run S simulated seconds and exit (default: until SIGINT/SIGTERM;
//                 a bare number does the same); headless either way
//   --speed X     simulated seconds per wall second (default 1; 0 = as fast as possible)
//   --port P      MAVLink telemetry link on UDP port P: sends to every ground station that
//                 sent to it in the last 10 s (QGroundControl, MAVProxy
//                 `--master=udpout:127.0.0.1:P`, pymavlink; several at once)
//   --listen ADDR listen on this IPv4 address (also --bind; default 127.0.0.1: this machine only;
//                 0.0.0.0 for ground stations elsewhere)
//   --link        what that port stands for: the APC220 radio (default: byte budget,
//                 signing policy) or the USB serial (full rate, may set the key)
//   --baud B      radio UART model: FIFO of --fifo bytes (default 1024) drained at
//                 B/10 bytes/s of simulated time (0 = no limit; default 9600 for radio)
//   --usb-port Q  a second UDP link standing for the USB serial
//   --out H:P     send to this address before anything was received
//   --params FILE parameter store (the EEPROM stand-in); default RAM only
//   --tlog FILE   the telemetry port's transmitted frames as a tlog (8-byte big-endian
//                 time in us + frame), stamped with the simulated time they left the wire
//   --stats FILE  counters as JSON at exit (bytes per message, utilisation, overflows)
//   --serial DEV  a serial device as a USB link (the HIL bridge's real serial path):
//                 a tty / pty path, or fd:N for an inherited pty master (serial_link.h);
//                 --serial-baud B sets a real UART's rate (default 921600)
// HIL: with HIL_ENABLE = 1 (set over a USB link) the first HIL_SENSOR switches to
// lockstep: the simulator's time_usec is the clock, one HIL_ACTUATOR_CONTROLS per frame.
// Until the plant-in-the-loop SITL lands, the vehicle inputs are those of a healthy
// vehicle at rest whose attitude the firmware integrates from a constant yaw rate
// (rate_selfcheck.cpp, ah_quat_propagate), checked against the closed form at exit.
#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>

#include "file_storage.h"
#include "hal/hal.h"
#include "mavlink/node.h"
#include "rate_selfcheck.h"
#include "serial_link.h"
#include "udp_link.h"

namespace ah::hal {
namespace {
uint32_t g_sim_us = 0;  // SITL owns the clock: it advances in lockstep with the loop
}
uint32_t micros() { return g_sim_us; }
void debug_write(const char *text) { std::fputs(text, stdout); }
void sim_advance_us(uint32_t us) { g_sim_us += us; }
}  // namespace ah::hal

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

struct Options {
    double duration = -1;
    double speed = 1.0;
    int port = 0;
    bool radio = true;
    long baud = -1;
    long fifo = 1024;
    int usb_port = 0;
    const char *out = nullptr;
    const char *params = nullptr;
    const char *tlog = nullptr;
    const char *stats = nullptr;
    const char *serial = nullptr;
    long serial_baud = 921600;
    const char *bind = nullptr;
};

[[noreturn]] void usage(const char *why)
{
    std::fprintf(stderr, "aerohook_sitl: %s (see the header of firmware/sitl/sitl_main.cpp)\n", why);
    std::exit(2);
}

double number(const char *s, const char *what)
{
    char *end = nullptr;
    const double v = std::strtod(s, &end);
    if (end == s || *end != '\0' || !std::isfinite(v)) usage(what);
    return v;
}

Options parse(int argc, char **argv)
{
    Options o;
    for (int k = 1; k < argc; ++k) {
        const char *a = argv[k];
        const bool has = k + 1 < argc;
        auto val = [&]() -> const char * {
            if (!has) usage("missing value");
            return argv[++k];
        };
        if (std::strcmp(a, "--duration") == 0) {
            o.duration = number(val(), "--duration needs seconds");
        } else if (std::strcmp(a, "--speed") == 0) {
            o.speed = number(val(), "--speed needs a factor");
        } else if (std::strcmp(a, "--port") == 0) {
            o.port = static_cast<int>(number(val(), "--port needs a number"));
        } else if (std::strcmp(a, "--usb-port") == 0) {
            o.usb_port = static_cast<int>(number(val(), "--usb-port needs a number"));
        } else if (std::strcmp(a, "--link") == 0) {
            const char *v = val();
            if (std::strcmp(v, "radio") != 0 && std::strcmp(v, "usb") != 0) usage("--link is radio or usb");
            o.radio = std::strcmp(v, "radio") == 0;
        } else if (std::strcmp(a, "--baud") == 0) {
            o.baud = static_cast<long>(number(val(), "--baud needs a number"));
        } else if (std::strcmp(a, "--fifo") == 0) {
            o.fifo = static_cast<long>(number(val(), "--fifo needs a number"));
        } else if (std::strcmp(a, "--out") == 0) {
            o.out = val();
        } else if (std::strcmp(a, "--params") == 0) {
            o.params = val();
        } else if (std::strcmp(a, "--tlog") == 0) {
            o.tlog = val();
        } else if (std::strcmp(a, "--stats") == 0) {
            o.stats = val();
        } else if (std::strcmp(a, "--listen") == 0 || std::strcmp(a, "--bind") == 0) {
            o.bind = val();
        } else if (std::strcmp(a, "--serial") == 0) {
            o.serial = val();
        } else if (std::strcmp(a, "--serial-baud") == 0) {
            o.serial_baud = static_cast<long>(number(val(), "--serial-baud needs a number"));
        } else if (a[0] != '-' && o.duration < 0) {
            o.duration = number(a, "seconds must be a number");
            o.speed = 0;  // the original `aerohook_sitl SECONDS`: headless, flat out
        } else {
            usage("unknown argument");
        }
    }
    if (o.baud < 0) o.baud = o.radio ? 9600 : 0;
    if (o.port < 0 || o.port > 65535 || o.usb_port < 0 || o.usb_port > 65535) usage("ports are 0..65535");
    if (o.speed < 0 || o.fifo < 64 || o.fifo > 4096 || o.baud < 0) usage("bad --speed, --fifo or --baud");
    return o;
}

void sleep_until(const timespec &start, double wall_s)
{
    timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    const double ahead = wall_s - ((now.tv_sec - start.tv_sec) + 1e-9 * (now.tv_nsec - start.tv_nsec));
    if (ahead > 0) {
        timespec d;
        d.tv_sec = static_cast<time_t>(ahead);
        d.tv_nsec = static_cast<long>((ahead - d.tv_sec) * 1e9);
        nanosleep(&d, nullptr);
    }
}

void write_stats(const char *path, const ah::mav::Node &node, const ah::sitl::UdpLink *links[], const long *bauds,
                 const char *const *kinds, double sim_s)
{
    std::FILE *f = std::fopen(path, "w");
    if (f == nullptr) return;
    std::fprintf(f, "{\"sim_s\": %.6f, \"armed\": %s, \"mode\": %u, \"failsafe\": %u, \"links\": [", sim_s,
                 node.outputs().armed ? "true" : "false", node.outputs().mode, node.failsafe_active());
    for (int k = 0; k < node.link_count() && links[k] != nullptr; ++k) {  // UDP links (serial last, not listed)
        const auto &c = node.counters(k);
        const double cap = bauds[k] > 0 ? bauds[k] / 10.0 * sim_s : 0;
        std::fprintf(f,
                     "%s{\"kind\": \"%s\", \"baud\": %ld, \"budget_bytes_per_s\": %u, \"wire_bytes\": %llu, "
                     "\"utilisation\": %.6f, \"uart_overflows\": %u, \"fifo_max\": %zu, \"tx_bytes\": %u, "
                     "\"tx_frames\": %u, \"tx_overflows\": %u, \"tx_deferred\": %u, \"text_dropped\": %u, "
                     "\"rx_frames\": %u, \"rx_bad_crc\": %u, \"rx_bad_signature\": %u, \"rx_refused\": %u, "
                     "\"hb_max_gap_us\": %u, \"tally\": [",
                     k ? ", " : "", kinds[k], bauds[k], node.budget_bytes_per_s(k),
                     static_cast<unsigned long long>(links[k]->wire_bytes()),
                     cap > 0 ? links[k]->wire_bytes() / cap : 0.0, links[k]->overflows(), links[k]->max_fill(),
                     c.tx_bytes, c.tx_frames, c.tx_overflows, c.tx_deferred, c.text_dropped, c.rx_frames, c.rx_bad_crc,
                     c.rx_bad_signature, c.rx_refused, c.hb_max_gap_us);
        int n = 0;
        const ah::mav::MsgTally *t = node.tally(k, &n);
        for (int j = 0; j < n; ++j) {
            std::fprintf(f, "%s{\"msgid\": %u, \"frames\": %u, \"bytes\": %u}", j ? ", " : "", t[j].msgid, t[j].frames,
                         t[j].bytes);
        }
        std::fprintf(f, "]}");
    }
    std::fprintf(f, "]}\n");
    std::fclose(f);
}

}  // namespace

int main(int argc, char **argv)
{
    const Options opt = parse(argc, argv);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);

    static ah::sitl::FileStorage storage(opt.params);
    static ah::sitl::UdpLink tel, usb;
    static ah::sitl::SerialLink serial;
    static ah::mav::Node node;
    const ah::sitl::UdpLink *stat_links[3] = {};
    long stat_baud[3] = {0, 0, 0};
    const char *stat_kind[3] = {};
    std::FILE *tlog = nullptr;
    if (opt.port) {
        if (!tel.open(static_cast<uint16_t>(opt.port), static_cast<uint32_t>(opt.radio ? opt.baud : 0),
                      static_cast<size_t>(opt.fifo), opt.bind)) {
            std::fprintf(stderr, "aerohook_sitl: cannot bind UDP %s:%d\n", opt.bind ? opt.bind : "127.0.0.1", opt.port);
            return 2;
        }
        if (opt.out) {
            char host[64] = {};
            const char *colon = std::strrchr(opt.out, ':');
            if (colon == nullptr || colon - opt.out >= 63) usage("--out is HOST:PORT");
            std::memcpy(host, opt.out, static_cast<size_t>(colon - opt.out));
            if (!tel.set_peer(host, static_cast<uint16_t>(std::atoi(colon + 1)))) usage("--out host must be an IPv4 address");
        }
        if (opt.tlog) {
            tlog = std::fopen(opt.tlog, "wb");
            if (tlog == nullptr) usage("cannot write --tlog");
            tel.set_tlog(tlog);
        }
    }
    if (opt.usb_port && !usb.open(static_cast<uint16_t>(opt.usb_port), 0, 1024, opt.bind)) {
        std::fprintf(stderr, "aerohook_sitl: cannot bind UDP %s:%d\n", opt.bind ? opt.bind : "127.0.0.1", opt.usb_port);
        return 2;
    }
    if (opt.serial && !serial.open(opt.serial, static_cast<uint32_t>(opt.serial_baud))) {
        std::fprintf(stderr, "aerohook_sitl: cannot open serial device %s\n", opt.serial);
        return 2;
    }

    auto boot = [&]() {
        ah::mav::NodeConfig cfg;
        cfg.radio_fifo_bytes = static_cast<uint32_t>(opt.fifo);
        const auto r = node.init(&storage, cfg, ah::hal::micros());
        int n = 0;
        if (opt.port) {
            node.add_link(&tel, opt.radio ? ah::mav::LinkKind::Radio : ah::mav::LinkKind::Usb, 0, ah::hal::micros());
            stat_links[n] = &tel;
            stat_baud[n] = opt.radio ? opt.baud : 0;
            stat_kind[n++] = opt.radio ? "radio" : "usb";
        }
        if (opt.usb_port) {
            node.add_link(&usb, ah::mav::LinkKind::Usb, 1, ah::hal::micros());
            stat_links[n] = &usb;
            stat_kind[n++] = "usb";
        }
        if (opt.serial) node.add_link(&serial, ah::mav::LinkKind::Usb, 2, ah::hal::micros());
        node.statustext(MAV_SEVERITY_INFO, r == ah::mav::ParamLoadResult::Loaded ? "aerohook SITL: parameters loaded"
                                                                                  : "aerohook SITL: parameter defaults");
    };

    const double omega[3] = {0.0, 0.0, 1.0};
    ah::sitl::setup();
    boot();
    timespec wall0;
    clock_gettime(CLOCK_MONOTONIC, &wall0);
    long k = 0;
    ah::mav::VehicleInputs in;
    in.sensors.present = in.sensors.enabled = in.sensors.healthy =
        MAV_SYS_STATUS_SENSOR_3D_GYRO | MAV_SYS_STATUS_SENSOR_3D_ACCEL | MAV_SYS_STATUS_SENSOR_3D_MAG |
        MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE | MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS;
    in.battery.valid = true;
    in.battery.voltage_v = 16.0f;
    in.battery.current_a = 0.5f;
    in.battery.remaining_pct = 100;
    in.baro.pressure_hpa = 1013.25;
    in.baro.temperature_c = 25.0;
    in.imu.accel[2] = 9.80665;  // specific force at rest, FLU
    in.imu.mag[0] = 0.2;
    in.imu.mag[2] = -0.4;
    in.estimator.converged = true;
    for (int j = 0; j < 3; ++j) {
        in.estimator.pos_std[j] = 0.01;
        in.estimator.att_std[j] = 0.005;
    }
    // HIL lockstep (HIL_ENABLE = 1, HIL_SENSOR over a USB link): after the first
    // HIL_SENSOR the simulator owns the clock: each sensor frame advances the firmware
    // to its time_usec, runs one pass and is answered by HIL_ACTUATOR_CONTROLS with the
    // same time_usec; without sensor frames time stands still.
    bool lockstep = false;
    uint64_t hil_last_us = 0;
    uint64_t sim_total_us = 0;
    const uint64_t dur_us = opt.duration >= 0 ? static_cast<uint64_t>(std::llround(opt.duration * 1e6)) : UINT64_MAX;
    while (sim_total_us < dur_us && !g_stop) {
        uint32_t step_us = 1000;
        if (lockstep) {
            while (!node.outputs().hil.fresh && !g_stop) {  // frozen clock: links only
                node.update(ah::hal::micros(), in);
                if (opt.port) tel.drain(ah::hal::micros());
                if (opt.usb_port) usb.drain(ah::hal::micros());
                if (opt.serial) serial.drain();
                const timespec nap{0, 200000};
                nanosleep(&nap, nullptr);
            }
            if (g_stop) break;
            const uint64_t t = node.outputs().hil.time_us;
            step_us = t > hil_last_us && t - hil_last_us < 1000000u ? static_cast<uint32_t>(t - hil_last_us) : 1000u;
            hil_last_us = t;
            const auto &h = node.outputs().hil;
            for (int j = 0; j < 3; ++j) {
                in.imu.accel[j] = h.imu.accel[j];
                in.imu.gyro[j] = h.imu.gyro[j];
                in.imu.mag[j] = h.imu.mag[j];
            }
            in.baro.pressure_hpa = h.baro.pressure_hpa;
            if (h.joints_fresh) {
                for (int j = 0; j < 2; ++j) in.joints.position[j] = h.joint_pos[j];
            }
        }
        ah::sitl::step(omega, step_us * 1e-6);
        ah::hal::sim_advance_us(step_us);
        sim_total_us += step_us;
        ++k;
        const auto &s = ah::sitl::status();
        const uint32_t now = ah::hal::micros();
        for (int j = 0; j < 4; ++j) in.estimator.q[j] = s.q[j];
        in.estimator.omega[2] = omega[2];
        in.estimator.time_us = now;
        in.imu.time_us = now;
        if (!lockstep) in.imu.gyro[2] = omega[2];
        in.airborne = node.outputs().armed;  // no plant yet: an armed vehicle counts as flying
        const uint16_t pulse = node.outputs().armed ? 1100 : 1000;
        for (auto &p : in.esc_pulse_us) p = pulse;
        if (!lockstep) {
            for (int j = 0; j < 2; ++j) in.joints.position[j] = node.outputs().joint_target[j];
        }
        in.joints.torque_enabled = in.joints.health = 3;
        node.update(now, in);
        if (node.outputs().hil.fresh) {
            if (!lockstep) {
                lockstep = true;  // the first sensor frame: from now on the simulator's clock
                hil_last_us = node.outputs().hil.time_us;
            }
            // ESC outputs as -1..1 controls: idle when armed (no controller in this SITL yet)
            float controls[16] = {};
            for (int j = 0; j < 4; ++j) controls[j] = (in.esc_pulse_us[j] - 1000) / 1000.0f;
            node.send_hil_actuator_controls(node.outputs().hil.time_us, controls);
            node.outputs_mut().hil.fresh = false;
            node.outputs_mut().hil.joints_fresh = false;
        }
        if (opt.port) tel.drain(now);
        if (opt.usb_port) usb.drain(now);
        if (opt.serial) serial.drain();
        if (node.outputs().reboot_requested) boot();  // the ACK went out in this update
        if (opt.speed > 0 && !lockstep) sleep_until(wall0, sim_total_us * 1e-6 / opt.speed);
    }
    if (tlog) std::fclose(tlog);
    const double sim_s = ah::hal::micros() * 1e-6;
    if (opt.stats) write_stats(opt.stats, node, stat_links, stat_baud, stat_kind, sim_s);
    const auto &s = ah::sitl::status();
    const double angle = omega[2] * sim_total_us * 1e-6;
    std::printf("sitl: %lu loops in %.3f s simulated; q = [%.9f %.9f %.9f %.9f]; closed form z-angle %.6f rad -> q_w %.9f\n",
                static_cast<unsigned long>(s.loops), sim_s, s.q[0], s.q[1], s.q[2], s.q[3], angle, std::cos(angle / 2));
    return std::fabs(s.q[0] - std::cos(angle / 2)) < 1e-9 ? 0 : 1;
}
