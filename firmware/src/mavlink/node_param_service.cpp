// node_param_service.cpp — the parameter service of mav::Node: PARAM_SET checked and
// answered with PARAM_VALUE (or a STATUSTEXT saying why not), typed sets from
// commands, and what a changed parameter reconfigures (links, rates, signing).
// PARAM_REQUEST_LIST / _READ only mark indices (node_rx.cpp); node_telemetry.cpp
// sends them.
#include "mavlink/node.h"

#include <cstring>

#include "mavlink/text.h"
#include "hal/flashmem.h"

namespace ah::mav {

namespace {


AH_FLASHMEM const char *set_result_text(ParamSetResult r)
{
    switch (r) {
    case ParamSetResult::UnknownName: return "unknown";
    case ParamSetResult::WrongType: return "wrong type";
    case ParamSetResult::OutOfRange: return "out of range";
    case ParamSetResult::NotFinite: return "not finite";
    case ParamSetResult::UsbOnly: return "USB only";
    case ParamSetResult::NotAllowed: return "not one of its allowed values";
    default: return "ok";
    }
}

}  // namespace

AH_FLASHMEM void Node::handle_param_set(Link &l, const mavlink_message_t &msg)
{
    mavlink_param_set_t p;
    mavlink_msg_param_set_decode(&msg, &p);
    if (!target_is_us(p.target_system)) return;
    const int idx = Params::find(p.param_id);
    if (idx < 0) {
        TextBuf t;
        t.add("PARAM_SET ").add_n(p.param_id, 16).add(": no such parameter");
        queue_text(l, MAV_SEVERITY_WARNING, t.c_str());
        return;
    }
    param_client_encoding(l, idx, p.param_value, p.param_type);  // gcs_link.cpp
    const ParamSetResult r = params_.set_from_wire(idx, p.param_value, p.param_type, l.kind == LinkKind::Radio);
    if (r != ParamSetResult::Ok) {
        // the protocol wants the current (unchanged) value echoed, plus the reason
        l.param_pending.set(idx);
        const ah_param_def_t &d = Params::def(idx);
        TextBuf t;
        t.add(d.name).add(" refused: ").add(set_result_text(r));
        if (r == ParamSetResult::OutOfRange) {
            const int dec = d.type == 9 ? 3 : 0;
            t.add(" [").add_num(d.min, dec).add(",").add_num(d.max, dec).add("]");
        }
        queue_text(l, MAV_SEVERITY_WARNING, t.c_str());
        return;
    }
    param_changed(idx);
}

AH_FLASHMEM ParamSetResult Node::set_param(int index, float wire, uint8_t wire_type)
{
    const ParamSetResult r = params_.set_from_wire(index, wire, wire_type, false);
    if (r == ParamSetResult::Ok) param_changed(index);
    return r;
}

AH_FLASHMEM ParamSetResult Node::set_param_int(int index, int32_t value)
{
    if (index < 0 || index >= Params::count()) return ParamSetResult::UnknownName;
    if (Params::def(index).type == MAV_PARAM_TYPE_REAL32) return ParamSetResult::WrongType;
    // byte-wise in the float's 4 bytes (MAVLink parameter protocol, byte-wise encoding), as a ground station sends it
    const uint32_t u = static_cast<uint32_t>(value);
    float wire;
    std::memcpy(&wire, &u, sizeof wire);
    return set_param(index, wire, Params::def(index).type);
}

AH_FLASHMEM void Node::param_changed(int idx)
{
    ++params_gen_;
    (void)params_.save(storage_);
    if (idx == AH_PARAM_SIGN_RADIO) {
        for (int k = 0; k < n_links_; ++k) configure_signing(links_[k]);
    }
    const bool rates = idx == AH_PARAM_RADIO_BAUD || idx == AH_PARAM_TEL_RADIO_FRAC || idx == AH_PARAM_TEL_USB_HZ ||
                       std::strncmp(Params::def(idx).name, "TEL_", 4) == 0;
    const bool line = idx == AH_PARAM_RADIO_BAUD || idx == AH_PARAM_COMP_BAUD;
    for (int k = 0; k < n_links_; ++k) {
        Link &l = links_[k];
        if (rates) configure_rates(l);
        l.param_pending.set(idx);  // every link hears the new value
        // the new line rate once the echo (and what is queued before it) has left at
        // the old one: 128 bytes of 10 bits, plus 50 ms
        if (line && l.io->baud() != 0) {
            const uint32_t old_baud = l.io->baud();
            l.line_change_due_us = (now_us_ + 50000u + static_cast<uint32_t>(1280000000ull / old_baud)) | 1u;
        }
    }
}

}  // namespace ah::mav
