// dxl_cycle_bench.cpp — CPU cost of one 200 Hz Dynamixel cycle of the firmware
// (Xh430Chain: SYNC_WRITE Goal Current for 2 servos, SYNC_READ of the 21-byte
// present-state block, parsing of both status packets, decoding to SI), counted in
// instructions on the Cortex-M7 under qemu (`make dxl-bench`). Prints figures, never
// gates. The UART here answers instantly with pre-built status packets (a memcpy,
// counted in), so the figure is CPU work only, not bus time.
#include <cstdio>
#include <cstring>

#include "dynamixel/xh430_chain.h"

extern "C" unsigned long long ah_test_counter(void);
extern "C" const char *ah_test_counter_unit(void);

using namespace ah;

namespace {

class ReplyingUart final : public hal::Uart {
public:
    bool begin(const hal::UartConfig &cfg) override { baud_ = cfg.baud; return true; }
    uint32_t baud() const override { return baud_; }
    size_t write(const uint8_t *data, size_t n) override
    {
        // answer by instruction (byte 7) and ID (byte 4) with a pre-built status packet
        const uint8_t inst = data[7], id = data[4];
        if (inst == dxl::kPing) queue(ping_[id - 1], ping_len_[id - 1]);
        else if (inst == dxl::kWrite) queue(ack_[id - 1], ack_len_[id - 1]);
        else if (inst == dxl::kSyncRead) {
            queue(state_[0], state_len_[0]);
            queue(state_[1], state_len_[1]);
        }
        return n;
    }
    size_t write_space() const override { return 256; }
    bool tx_complete() const override { return true; }
    size_t read(uint8_t *out, size_t n) override
    {
        const size_t k = n < rx_len_ - rx_pos_ ? n : rx_len_ - rx_pos_;
        std::memcpy(out, rx_ + rx_pos_, k);
        rx_pos_ += k;
        if (rx_pos_ == rx_len_) rx_pos_ = rx_len_ = 0;
        return k;
    }
    size_t available() const override { return rx_len_ - rx_pos_; }
    void discard_input() override { rx_pos_ = rx_len_ = 0; }

    void prepare()
    {
        for (uint8_t k = 0; k < 2; ++k) {
            const uint8_t id = static_cast<uint8_t>(k + 1);
            const uint8_t ping[4] = {0, 0xF2, 0x03, 48};  // error, model 1010, firmware
            ping_len_[k] = dxl::build_packet(ping_[k], sizeof ping_[k], id, dxl::kStatus, ping, 4);
            const uint8_t ok = 0;
            ack_len_[k] = dxl::build_packet(ack_[k], sizeof ack_[k], id, dxl::kStatus, &ok, 1);
            uint8_t st[22] = {0};
            st[1] = 0x2C; st[2] = 0x01;                  // current 300
            st[3] = 0x10;                                 // velocity 16
            st[7] = 0x00; st[8] = 0x09;                  // position 2304
            st[19] = 120;                                 // 12.0 V
            st[21] = 31;                                  // 31 C
            state_len_[k] = dxl::build_packet(state_[k], sizeof state_[k], id, dxl::kStatus, st, 22);
        }
    }

private:
    void queue(const uint8_t *p, size_t n)
    {
        if (rx_len_ + n <= sizeof rx_) {
            std::memcpy(rx_ + rx_len_, p, n);
            rx_len_ += n;
        }
    }
    uint32_t baud_ = 0;
    uint8_t rx_[256] = {};
    size_t rx_len_ = 0, rx_pos_ = 0;
    uint8_t ping_[2][32] = {}, ack_[2][32] = {}, state_[2][64] = {};
    size_t ping_len_[2] = {}, ack_len_[2] = {}, state_len_[2] = {};
};

}  // namespace

int main()
{
    ReplyingUart uart;
    uart.prepare();
    hal::UartConfig uc;
    uc.baud = 4000000;
    uart.begin(uc);
    dxl::Xh430Chain chain(uart);
    dxl::ChainConfig cfg;
    uint32_t t = 0;
    chain.begin(cfg, t);
    for (int k = 0; k < 100 && chain.phase() != dxl::ChainPhase::Running; ++k) chain.step(t += 10);
    if (chain.phase() != dxl::ChainPhase::Running) {
        std::printf("dxl bench: set-up did not complete\n");
        return 1;
    }
    // let the first cycle run, then measure whole cycles: every step() call from one
    // cycle start to the decoded state (the chain needs three passes per cycle)
    for (int k = 0; k < 10; ++k) chain.step(t += 10);
    const int cycles = 50;
    unsigned long long total = 0, worst = 0;
    uint32_t start = (t / 5000 + 1) * 5000;
    for (int c = 0; c < cycles; ++c, start += 5000) {
        chain.set_torque(0, 0.4, start);
        chain.set_torque(1, -0.2, start);
        const uint32_t before = chain.cycles();
        const unsigned long long c0 = ah_test_counter();
        for (uint32_t s = 0; s < 20 && chain.cycles() == before; ++s) chain.step(start + s);
        const unsigned long long d = ah_test_counter() - c0;
        total += d;
        if (d > worst) worst = d;
    }
    const dxl::JointState &j = chain.joint(0);
    std::printf("dxl cycle (2 servos, sync write + sync read + decode): %llu %s mean, %llu worst "
                "(position %.4f rad, current %.4f A, cycles %lu)\n",
                total / cycles, ah_test_counter_unit(), worst, j.position_rad, j.current_a,
                static_cast<unsigned long>(chain.cycles()));
    return j.current_a > 0.0 ? 0 : 1;
}
