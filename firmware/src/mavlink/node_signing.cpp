// node_signing.cpp — MAVLink 2 message signing of mav::Node: the per-link policy
// (enforced on the radio once a key exists and SIGN_RADIO = 1) and the
// accept-unsigned callback the library asks. SETUP_SIGNING is received in node_rx.cpp;
// the signing clock advances in Node::update.
#include "mavlink/node.h"

#include <cstring>

#include "mavlink/node_internal.h"
#include "hal/flashmem.h"

namespace ah::mav {

// With signing enforced on a link, every frame must be signed (MAVLink 2 message
// signing: "accept unsigned" is a per-system choice; here it is never). A HEARTBEAT
// is no exception: an unsigned one from anyone in radio range would otherwise keep
// the GCS-loss failsafe from firing. The library counts nothing itself: rx_byte does.
bool accept_unsigned(const mavlink_status_t *, uint32_t) { return false; }

AH_FLASHMEM void Node::configure_signing(Link &l)
{
    // signing is enforced on the radio once a key exists and SIGN_RADIO = 1; the USB
    // link (physical access) and the Pi's wired UART stay open
    l.signing_on = l.kind == LinkKind::Radio && params_.has_key() && params_.i(AH_PARAM_SIGN_RADIO) == 1;
    std::memcpy(l.signing.secret_key, params_.key(), 32);
    l.signing.flags = l.signing_on ? MAVLINK_SIGNING_FLAG_SIGN_OUTGOING : 0;
    if (l.signing.timestamp < params_.sign_timestamp()) l.signing.timestamp = params_.sign_timestamp();
    m_mavlink_status[l.chan].signing = l.signing_on ? &l.signing : nullptr;
}

}  // namespace ah::mav
