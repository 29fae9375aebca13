// params.cpp — parameter values, range checks and the persisted image. The image is
// serialised byte by byte in little-endian order (independent of the CPU), laid out:
//   magic "AHPM" u32 | version u16 | count u16 | table hash u32 | reserved u32 |
//   values (count x 4 bytes) | key[32] | key_set u8 | sign timestamp u64 | CRC-32 u32
#include "mavlink/params.h"

#include <cmath>
#include <cstring>
#include "hal/flashmem.h"

namespace ah::mav {
namespace {
constexpr uint32_t kMagic = 0x4D504841u;  // "AHPM" little-endian
constexpr uint8_t kTypeUint8 = 1, kTypeInt32 = 6, kTypeReal32 = 9;

AH_FLASHMEM void put_u32(uint8_t *p, uint32_t v)
{
    for (int k = 0; k < 4; ++k) p[k] = static_cast<uint8_t>(v >> (8 * k));
}
AH_FLASHMEM uint32_t get_u32(const uint8_t *p)
{
    uint32_t v = 0;
    for (int k = 0; k < 4; ++k) v |= static_cast<uint32_t>(p[k]) << (8 * k);
    return v;
}
uint32_t float_bits(float f)
{
    uint32_t u;
    std::memcpy(&u, &f, 4);
    return u;
}
float bits_float(uint32_t u)
{
    float f;
    std::memcpy(&f, &u, 4);
    return f;
}
}  // namespace

AH_FLASHMEM uint32_t crc32_ieee(const uint8_t *data, size_t n)
{
    uint32_t crc = 0xFFFFFFFFu;
    for (size_t k = 0; k < n; ++k) {
        crc ^= data[k];
        for (int b = 0; b < 8; ++b) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return ~crc;
}

AH_FLASHMEM void Params::set_defaults()
{
    for (int k = 0; k < AH_PARAM_COUNT; ++k) {
        const ah_param_def_t &d = ah_param_table[k];
        if (d.type == kTypeReal32) {
            v_[k].f = d.def;
        } else {
            v_[k].i = static_cast<int32_t>(d.def);
        }
    }
}

AH_FLASHMEM int Params::find(const char *id)
{
    char name[17];
    std::memcpy(name, id, 16);
    name[16] = '\0';
    for (int k = 0; k < AH_PARAM_COUNT; ++k) {
        if (std::strcmp(name, ah_param_table[k].name) == 0) return k;
    }
    return -1;
}

AH_FLASHMEM float Params::wire_value(int index) const
{
    const ah_param_def_t &d = ah_param_table[index];
    if (d.type == kTypeReal32) return v_[index].f;
    // byte-wise (MAVLink parameter protocol, byte-wise encoding): the integer's bytes inside the float's 4 bytes
    uint32_t u = 0;
    if (d.type == kTypeUint8) {
        u = static_cast<uint8_t>(v_[index].i);
    } else {
        u = static_cast<uint32_t>(v_[index].i);
    }
    return bits_float(u);
}

AH_FLASHMEM bool Params::looks_c_cast(float wire, uint8_t wire_type)
{
    if (!std::isfinite(wire) || wire != std::trunc(wire) || !(std::fabs(wire) < 2.2e9f)) return false;
    return wire_type == kTypeReal32 || std::fabs(wire) >= 1.0f;
}

AH_FLASHMEM float Params::cast_value(int index) const
{
    const ah_param_def_t &d = ah_param_table[index];
    return d.type == kTypeReal32 ? v_[index].f : static_cast<float>(v_[index].i);
}

AH_FLASHMEM uint8_t Params::wire_type(int index)
{
    // integers travel as INT32 (every uint8 value fits): clients that list only
    // INT32 and REAL32 parameters (MAVSDK) then see them all
    return ah_param_table[index].type == kTypeReal32 ? kTypeReal32 : kTypeInt32;
}

AH_FLASHMEM ParamSetResult Params::set_from_wire(int index, float wire, uint8_t wire_type, bool from_radio)
{
    if (index < 0 || index >= AH_PARAM_COUNT) return ParamSetResult::UnknownName;
    const ah_param_def_t &d = ah_param_table[index];
    // an integer parameter takes any integer MAV_PARAM_TYPE (MAVSDK and QGC send
    // INT32 for every integer, as PARAM_VALUE announces them)
    const bool int_wire = (wire_type >= kTypeUint8 && wire_type <= kTypeInt32) || wire_type == kTypeReal32;
    if (wire_type != d.type && !(d.type != kTypeReal32 && int_wire)) return ParamSetResult::WrongType;
    if (d.type != kTypeReal32 && wire_type == kTypeReal32 && !(std::isfinite(wire) && wire == std::trunc(wire))) {
        return ParamSetResult::WrongType;  // a REAL32 for an integer: only a whole C-cast value (MAVProxy sends these)
    }
    if (from_radio && d.usb_only) return ParamSetResult::UsbOnly;
    if (d.type == kTypeReal32) {
        if (!std::isfinite(wire)) return ParamSetResult::NotFinite;
        if (!(wire >= d.min && wire <= d.max)) return ParamSetResult::OutOfRange;
        v_[index].f = wire;
        return ParamSetResult::Ok;
    }
    const uint32_t u = float_bits(wire);
    int64_t value = 0;
    if (looks_c_cast(wire, wire_type)) {
        // C-cast encoding (ArduPilot's, what MAVProxy sends): a whole float. Byte-wise
        // integers below 2^30 are denormal or fractional floats, so the two never
        // meet in this vehicle's ranges (mavlink.io services/parameter.md "Parameter Encoding")
        value = static_cast<int64_t>(wire);
    } else if (d.type == kTypeUint8 && wire_type == kTypeUint8) {
        if (u > 0xFFu) return ParamSetResult::OutOfRange;  // stray bytes beyond the uint8
        value = static_cast<int64_t>(u);
    } else if (d.type == kTypeInt32 || d.type == kTypeUint8) {
        value = static_cast<int32_t>(u);
    } else {
        return ParamSetResult::WrongType;
    }
    if (value < static_cast<int64_t>(d.min) || value > static_cast<int64_t>(d.max)) return ParamSetResult::OutOfRange;
    if (d.n_values != 0) {
        bool listed = false;
        for (uint8_t k = 0; k < d.n_values; ++k) listed = listed || d.values[k] == value;
        if (!listed) return ParamSetResult::NotAllowed;
    }
    v_[index].i = static_cast<int32_t>(value);
    return ParamSetResult::Ok;
}

AH_FLASHMEM void Params::set_key(const uint8_t key[32], uint64_t timestamp)
{
    std::memcpy(key_, key, 32);
    bool any = false;
    for (int k = 0; k < 32; ++k) any = any || key_[k] != 0;
    key_set_ = any ? 1 : 0;  // an all-zero key turns signing off (SETUP_SIGNING semantics)
    if (timestamp > sign_ts_) sign_ts_ = timestamp;
}

AH_FLASHMEM bool Params::save(Storage *storage) const
{
    if (storage == nullptr || storage->size() < kImageSize) return false;
    uint8_t img[kImageSize];
    put_u32(img, kMagic);
    img[4] = static_cast<uint8_t>(kImageVersion);
    img[5] = static_cast<uint8_t>(kImageVersion >> 8);
    img[6] = static_cast<uint8_t>(AH_PARAM_COUNT);
    img[7] = static_cast<uint8_t>(AH_PARAM_COUNT >> 8);
    put_u32(img + 8, AH_PARAM_TABLE_HASH);
    put_u32(img + 12, 0);
    size_t o = 16;
    for (int k = 0; k < AH_PARAM_COUNT; ++k, o += 4) {
        put_u32(img + o, ah_param_table[k].type == kTypeReal32 ? float_bits(v_[k].f) : static_cast<uint32_t>(v_[k].i));
    }
    std::memcpy(img + o, key_, 32);
    o += 32;
    img[o++] = key_set_;
    put_u32(img + o, static_cast<uint32_t>(sign_ts_));
    put_u32(img + o + 4, static_cast<uint32_t>(sign_ts_ >> 32));
    o += 8;
    put_u32(img + o, crc32_ieee(img, o));
    return storage->write(0, img, kImageSize);
}

AH_FLASHMEM ParamLoadResult Params::load(Storage *storage)
{
    set_defaults();
    std::memset(key_, 0, sizeof key_);
    key_set_ = 0;
    sign_ts_ = 0;
    if (storage == nullptr || storage->size() < kImageSize) return ParamLoadResult::NoStorage;
    uint8_t img[kImageSize];
    if (!storage->read(0, img, kImageSize)) return ParamLoadResult::ReadFailed;
    if (get_u32(img) != kMagic) return ParamLoadResult::BadMagic;
    if ((img[4] | (img[5] << 8)) != kImageVersion) return ParamLoadResult::BadVersion;
    if ((img[6] | (img[7] << 8)) != AH_PARAM_COUNT || get_u32(img + 8) != AH_PARAM_TABLE_HASH)
        return ParamLoadResult::BadTable;
    if (get_u32(img + kImageSize - 4) != crc32_ieee(img, kImageSize - 4)) return ParamLoadResult::BadCrc;
    // the CRC held; still range-check every value so a store from a looser build
    // cannot smuggle in an out-of-range number (such a value keeps its default)
    size_t o = 16;
    for (int k = 0; k < AH_PARAM_COUNT; ++k, o += 4) {
        const ah_param_def_t &d = ah_param_table[k];
        const uint32_t u = get_u32(img + o);
        const float wire = d.type == kTypeReal32 ? bits_float(u) : bits_float(d.type == kTypeUint8 ? (u & 0xFFu) : u);
        (void)set_from_wire(k, wire, d.type, false);
    }
    std::memcpy(key_, img + o, 32);
    o += 32;
    key_set_ = img[o++] ? 1 : 0;
    sign_ts_ = static_cast<uint64_t>(get_u32(img + o)) | (static_cast<uint64_t>(get_u32(img + o + 4)) << 32);
    return ParamLoadResult::Loaded;
}

}  // namespace ah::mav
