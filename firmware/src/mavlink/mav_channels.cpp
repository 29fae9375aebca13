// mav_channels.cpp — storage for the MAVLink library's per-channel parser state and
// receive buffers (MAVLINK_EXTERNAL_RX_STATUS / _BUFFER in mav.h): one per link,
// allocated statically, zero-initialised (= parser idle); and the one copy of the
// generated message table (MAVLINK_GET_MSG_ENTRY in mav.h).
#include "mavlink/mav.h"

#if defined(MAVLINK_SEPARATE_HELPERS)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Waddress-of-packed-member"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wcast-align"
#include "mavlink_helpers.h"  // the one definition of the helpers (MAVLINK_SEPARATE_HELPERS, mav.h)
#pragma GCC diagnostic pop
#endif

#include <algorithm>
#include <iterator>

namespace {

// CRC-16/MCRF4XX (reflected polynomial 0x8408): entry i is the register's update for
// a low byte i, so crc' = (crc >> 8) ^ t[(crc ^ byte) & 0xFF] (crc_accumulate, mav.h)
constexpr AhCrcTable make_crc_table()
{
    AhCrcTable c{};
    for (int i = 0; i < 256; ++i) {
        uint16_t r = static_cast<uint16_t>(i);
        for (int b = 0; b < 8; ++b) r = static_cast<uint16_t>((r & 1u) ? (r >> 1) ^ 0x8408u : r >> 1);
        c.t[i] = r;
    }
    return c;
}

}  // namespace

constexpr AhCrcTable ah_mav_crc = make_crc_table();

mavlink_status_t m_mavlink_status[MAVLINK_COMM_NUM_BUFFERS];
mavlink_message_t m_mavlink_buffer[MAVLINK_COMM_NUM_BUFFERS];

// The table mavgen generates is sorted by message id; a binary search finds the entry
// (nullptr for an id this dialect does not know, as the library's own lookup returns).
const mavlink_msg_entry_t* mavlink_get_msg_entry(uint32_t msgid)
{
    static const mavlink_msg_entry_t kEntries[] = MAVLINK_MESSAGE_CRCS;
    const mavlink_msg_entry_t* end = kEntries + std::size(kEntries);
    const mavlink_msg_entry_t* e = std::lower_bound(
        kEntries, end, msgid, [](const mavlink_msg_entry_t& a, uint32_t id) { return a.msgid < id; });
    return (e != end && e->msgid == msgid) ? e : nullptr;
}
