// node_tx.cpp — what mav::Node queues and sends outside the stream schedule:
// COMMAND_ACK, STATUSTEXT (to one link or all), and the budget checks and tallies
// every transmitted frame goes through.
#include "mavlink/node.h"

#include <cstring>

#include "mavlink/text.h"

namespace ah::mav {

void Node::queue_ack(Link &l, uint16_t command, uint8_t result, const mavlink_message_t &req)
{
    if (l.ack_n >= 4) {  // oldest ACK lost; the sender re-sends on timeout
        std::memmove(&l.acks[0], &l.acks[1], 3 * sizeof(Ack));
        l.ack_n = 3;
    }
    l.acks[l.ack_n++] = Ack{command, result, req.sysid, req.compid};
}

void Node::queue_text(Link &l, uint8_t severity, const char *text)
{
    const int cap = static_cast<int>(sizeof l.texts / sizeof l.texts[0]);
    if (l.text_n >= cap) {
        ++l.c.text_dropped;
        return;
    }
    Text &t = l.texts[(l.text_head + l.text_n) % cap];
    t.severity = severity;
    size_t n = 0;
    while (n < 50 && text[n] != '\0') {
        t.text[n] = text[n];
        ++n;
    }
    t.text[n] = '\0';
    ++l.text_n;
}

void Node::statustext(uint8_t severity, const char *text)
{
    for (int k = 0; k < n_links_; ++k) queue_text(links_[k], severity, text);
}

bool Node::fits(Link &l, uint32_t max_payload, bool reserve_heartbeat) const
{
    const uint32_t sig = l.signing_on ? MAVLINK_SIGNATURE_BLOCK_LEN : 0u;
    const uint32_t need = max_payload + MAVLINK_NUM_NON_PAYLOAD_BYTES + sig;
    const uint32_t hb = reserve_heartbeat ? MAVLINK_MSG_ID_HEARTBEAT_LEN + MAVLINK_NUM_NON_PAYLOAD_BYTES + sig : 0u;
    if (need + hb > l.io->tx_space()) return false;
    return l.budget.unlimited() || l.budget.available() >= need + hb;
}

void Node::tally(Link &l, uint32_t msgid, uint32_t bytes)
{
    for (int k = 0; k < l.tally_n; ++k) {
        if (l.tally[k].msgid == msgid) {
            ++l.tally[k].frames;
            l.tally[k].bytes += bytes;
            return;
        }
    }
    if (l.tally_n < kMaxTally) l.tally[l.tally_n++] = MsgTally{msgid, 1, bytes};
}

bool Node::emit(Link &l, mavlink_message_t &msg)
{
    uint8_t buf[MAVLINK_MAX_PACKET_LEN];
    const uint16_t n = mavlink_msg_to_send_buffer(buf, &msg);
    if (n > l.io->tx_space() || l.io->write(buf, n) != n) {
        ++l.c.tx_overflows;
        --m_mavlink_status[l.chan].current_tx_seq;  // the frame never left: no gap in seq
        return false;
    }
    l.budget.consume(n);
    l.c.tx_bytes += n;
    ++l.c.tx_frames;
    tally(l, msg.msgid, n);
    return true;
}

}  // namespace ah::mav
