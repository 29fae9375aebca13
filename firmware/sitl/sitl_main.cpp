// sitl_main.cpp — the standalone SITL: the flight application (FlightApp, the code the
// Teensy flies) on the host simulation HAL of firmware/hostlib, as one process a ground
// station talks to over UDP or a serial device (sitl_board.h: what the chips measure,
// the bench or HIL frames). Host-only code: POSIX sockets, stdio and argument parsing
// live here and in firmware/sitl/, never in firmware/src.
//
// usage: aerohook_sitl [seconds] [--duration S] [--speed X] [--port P] [--link radio|usb]
//                      [--baud B] [--fifo N] [--out HOST:PORT] [--usb-port Q | --serial DEV]
//                      [--params FILE] [--tlog FILE] [--stats FILE]
//   --duration S  run S simulated seconds and exit (default: until SIGINT/SIGTERM;
//                 a bare number does the same); headless either way
//   --speed X     simulated seconds per wall second on the bench (default 1; 0 = as fast
//                 as possible); in HIL lockstep the simulator sets the pace
//   --port P      MAVLink telemetry link on UDP port P: sends to every ground station that
//                 sent to it in the last 10 s (QGroundControl, MAVProxy
//                 `--master=udpout:127.0.0.1:P`, pymavlink; several at once)
//   --listen ADDR listen on this IPv4 address (also --bind; default 127.0.0.1: this machine only;
//                 0.0.0.0 for ground stations elsewhere)
//   --link        what that port stands for: the APC220 radio (default: byte budget,
//                 signing policy) or the USB serial (full rate, may set the key, HIL)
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
// The board has three MAVLink links, the bench camera's companion link among them: the
// telemetry port and one of --usb-port / --serial.
// HIL: with HIL_ENABLE = 1 (set over a USB link) the first HIL_SENSOR switches to
// lockstep: the simulator's time_usec is the clock, one HIL_ACTUATOR_CONTROLS per frame.
#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>

#include "capi/app_api.h"
#include "capi/app_board.h"
#include "capi/sensors_api.h"
#include "file_storage.h"
#include "hil_tap.h"
#include "serial_link.h"
#include "sitl_board.h"
#include "udp_link.h"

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

// A UDP link of the node for the stats file.
struct StatLink {
    int node_index;
    const ah::sitl::UdpLink *udp;
    long baud;
    const char *kind;
};

void write_stats(const char *path, const ah::mav::Node &node, const StatLink *links, int n_links, double sim_s,
                 bool lockstep)
{
    std::FILE *f = std::fopen(path, "w");
    if (f == nullptr) return;
    std::fprintf(f, "{\"sim_s\": %.6f, \"hil_lockstep\": %s, \"armed\": %s, \"mode\": %u, \"failsafe\": %u, \"links\": [",
                 sim_s, lockstep ? "true" : "false", node.outputs().armed ? "true" : "false", node.outputs().mode,
                 node.failsafe_active());
    for (int j = 0; j < n_links; ++j) {
        const StatLink &s = links[j];
        const int k = s.node_index;
        const auto &c = node.counters(k);
        const double cap = s.baud > 0 ? s.baud / 10.0 * sim_s : 0;
        std::fprintf(f,
                     "%s{\"kind\": \"%s\", \"baud\": %ld, \"budget_bytes_per_s\": %u, \"wire_bytes\": %llu, "
                     "\"utilisation\": %.6f, \"uart_overflows\": %u, \"fifo_max\": %zu, \"tx_bytes\": %u, "
                     "\"tx_frames\": %u, \"tx_overflows\": %u, \"tx_deferred\": %u, \"text_dropped\": %u, "
                     "\"rx_frames\": %u, \"rx_bad_crc\": %u, \"rx_bad_signature\": %u, \"rx_refused\": %u, "
                     "\"hb_max_gap_us\": %u, \"tally\": [",
                     j ? ", " : "", s.kind, s.baud, node.budget_bytes_per_s(k),
                     static_cast<unsigned long long>(s.udp->wire_bytes()), cap > 0 ? s.udp->wire_bytes() / cap : 0.0,
                     s.udp->overflows(), s.udp->max_fill(), c.tx_bytes, c.tx_frames, c.tx_overflows, c.tx_deferred,
                     c.text_dropped, c.rx_frames, c.rx_bad_crc, c.rx_bad_signature, c.rx_refused, c.hb_max_gap_us);
        int n = 0;
        const ah::mav::MsgTally *t = node.tally(k, &n);
        for (int i = 0; i < n; ++i) {
            std::fprintf(f, "%s{\"msgid\": %u, \"frames\": %u, \"bytes\": %u}", i ? ", " : "", t[i].msgid, t[i].frames,
                         t[i].bytes);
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
    if (opt.usb_port && opt.serial) usage("--usb-port and --serial both want the board's third link: choose one");

    static ah::sitl::FileStorage storage(opt.params);
    static ah::sitl::UdpLink tel, usb;
    static ah::sitl::SerialLink serial;
    static ah::sitl::HilTap tel_tap(tel), usb_tap(usb), serial_tap(serial);
    static ah::sitl::CompanionLink companion;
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

    // the board's links: the telemetry port, the bench camera, the USB port or the serial device
    ah::hostlib::BoardPorts ports;
    ah::sitl::HilTap *taps[3] = {};  // the ground-station links HIL frames may come on (USB kind)
    StatLink stats[2];
    int n_stats = 0, n_node = 0;
    if (opt.port) {
        ports.links[0] = &tel_tap;
        ports.kinds[0] = opt.radio ? ah::mav::LinkKind::Radio : ah::mav::LinkKind::Usb;
        if (!opt.radio) taps[0] = &tel_tap;
        stats[n_stats++] = {n_node++, &tel, opt.radio ? opt.baud : 0, opt.radio ? "radio" : "usb"};
    }
    ports.links[1] = &companion;
    ports.kinds[1] = ah::mav::LinkKind::Companion;
    ++n_node;
    if (opt.usb_port || opt.serial) {
        ports.links[2] = opt.serial ? static_cast<ah::comm::ByteLink *>(&serial_tap) : &usb_tap;
        ports.kinds[2] = ah::mav::LinkKind::Usb;
        taps[2] = opt.serial ? &serial_tap : &usb_tap;
        if (opt.usb_port) stats[n_stats++] = {n_node, &usb, 0, "usb"};
    }
    ports.storage = &storage;
    const bool setup_ok = ah::sitl::board_boot(ports, 16.0);
    ah::app::FlightApp &app = *ah::hostlib::board_app();

    auto drain = [&]() {
        const uint64_t now = ah_sim_time_us();
        if (opt.port) tel.drain(now);
        if (opt.usb_port) usb.drain(now);
        if (opt.serial) serial.drain();
    };
    timespec wall0;
    clock_gettime(CLOCK_MONOTONIC, &wall0);
    constexpr uint32_t kBenchStepUs = 1000, kCameraPeriodUs = 33333;  // 1 kHz, the Pi camera's 30 Hz
    bool lockstep = false;
    uint64_t hil_last_us = 0, sim_total_us = 0, next_camera_us = 0;
    uint32_t hil_frames = 0, hil_refused = 0;
    const double still[2] = {0.0, 0.0};
    const uint64_t dur_us = opt.duration >= 0 ? static_cast<uint64_t>(std::llround(opt.duration * 1e6)) : UINT64_MAX;
    while (sim_total_us < dur_us && !g_stop) {
        if (opt.port) tel_tap.pump();  // every wired link, the radio too: the firmware reads the taps
        if (opt.usb_port) usb_tap.pump();
        if (opt.serial) serial_tap.pump();
        // HIL lockstep (HIL_ENABLE = 1, HIL_SENSOR over a USB link): each sensor frame
        // advances the firmware to its time_usec and is answered with the same time_usec;
        // without sensor frames time stands still
        const bool hil_on = app.node().params().i(AH_PARAM_HIL_ENABLE) == 1;
        ah::sitl::HilTap *from = nullptr;
        mavlink_hil_sensor_t h;
        for (ah::sitl::HilTap *t : taps) {
            if (t != nullptr && t->take_sensor(&h) && hil_on) from = t;
        }
        if (from != nullptr) {
            if (!ah::sitl::hil_sensors(h)) {
                ++hil_refused;  // a NaN in the frame: not applied, not answered
                continue;
            }
            const uint64_t t = h.time_usec;
            uint32_t dt = kBenchStepUs;
            if (lockstep && t > hil_last_us && t - hil_last_us < 1000000u) dt = static_cast<uint32_t>(t - hil_last_us);
            lockstep = true;
            hil_last_us = t;
            ++hil_frames;
            mavlink_ah_hil_joint_sensor_t j;
            double th[2] = {0.0, 0.0}, thd[2] = {0.0, 0.0};
            if (from->joints(&j)) {
                for (int k = 0; k < 2; ++k) {
                    th[k] = j.position[k];
                    thd[k] = j.velocity[k];
                }
            }
            ah::sitl::board_step(dt, th, thd);
            sim_total_us += dt;
            float controls[16];
            ah::sitl::board_controls(controls);
            app.node_mut().send_hil_actuator_controls(t, controls);  // on every USB link, as the Teensy would
            drain();
            continue;
        }
        if (lockstep) {  // frozen clock: links only
            drain();
            const timespec nap{0, 200000};
            nanosleep(&nap, nullptr);
            continue;
        }
        if (sim_total_us >= next_camera_us) {
            ah::sitl::bench_camera(companion);
            next_camera_us += kCameraPeriodUs;
        }
        ah::sitl::bench_sensors();
        ah::sitl::board_step(kBenchStepUs, still, still);
        sim_total_us += kBenchStepUs;
        drain();
        if (opt.speed > 0) sleep_until(wall0, sim_total_us * 1e-6 / opt.speed);
    }
    if (tlog) std::fclose(tlog);
    const double sim_s = sim_total_us * 1e-6;
    if (opt.stats) write_stats(opt.stats, app.node(), stats, n_stats, sim_s, lockstep);
    std::printf("sitl: FlightApp %lu passes in %.3f s simulated, %s, %u HIL frames (%u refused), %s, set-up %s\n",
                static_cast<unsigned long>(app.counters().passes), sim_s, lockstep ? "HIL lockstep" : "bench",
                hil_frames, hil_refused, app.node().outputs().armed ? "armed" : "disarmed", setup_ok ? "ok" : "FAILED");
    return setup_ok ? 0 : 1;
}
