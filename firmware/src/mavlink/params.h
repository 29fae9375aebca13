// params.h — the firmware's tunable parameters: values, range-checked sets and a
// persisted image (version + table hash + CRC-32, so a corrupt or foreign store
// falls back to the defaults). The table (names, types, units, ranges, defaults)
// is generated from params.toml (param_table.h). The MAVLink 2 signing key and
// timestamp are stored in the same image, never exposed as parameters.
#pragma once

#include <cstddef>
#include <cstdint>

#include "mavlink/param_table.h"
#include "mavlink/storage.h"

namespace ah::mav {

enum class ParamSetResult : uint8_t { Ok, UnknownName, WrongType, OutOfRange, NotFinite, UsbOnly, NotAllowed };

enum class ParamLoadResult : uint8_t { Loaded, NoStorage, ReadFailed, BadMagic, BadVersion, BadTable, BadCrc };

class Params {
public:
    static constexpr uint16_t kImageVersion = 1;
    static constexpr size_t kImageSize = 16 + 4 * AH_PARAM_COUNT + 32 + 1 + 8 + 4;

    void set_defaults();
    ParamLoadResult load(Storage *storage);   // on any failure: defaults, reason returned
    bool save(Storage *storage) const;

    // Index of the parameter named by a MAVLink param_id (char[16], NUL-terminated
    // only if shorter), or -1.
    static int find(const char *param_id16);
    static int count() { return AH_PARAM_COUNT; }
    static const ah_param_def_t &def(int index) { return ah_param_table[index]; }

    // Value as it travels in PARAM_VALUE.param_value: REAL32 as is, integers byte-wise.
    float wire_value(int index) const;
    // MAV_PARAM_TYPE announced in PARAM_VALUE: REAL32, or INT32 for every integer.
    static uint8_t wire_type(int index);
    // The C-cast encoding (ArduPilot's): integers as float values. looks_c_cast tells
    // a C-cast integer in a PARAM_SET from a byte-wise one (whole floats; byte-wise
    // integers of this vehicle's ranges are denormal or fractional as floats).
    float cast_value(int index) const;
    static bool looks_c_cast(float wire, uint8_t wire_type);
    // A PARAM_SET: checks type, finiteness, range and the radio's rights; the value
    // is unchanged unless Ok.
    ParamSetResult set_from_wire(int index, float wire, uint8_t wire_type, bool from_radio);

    float f(int index) const { return v_[index].f; }
    int32_t i(int index) const { return v_[index].i; }

    // MAVLink 2 signing secret (32 bytes) and the last signing timestamp (10 us units).
    bool has_key() const { return key_set_ != 0; }
    const uint8_t *key() const { return key_; }
    void set_key(const uint8_t key[32], uint64_t timestamp);
    uint64_t sign_timestamp() const { return sign_ts_; }
    void set_sign_timestamp(uint64_t ts) { sign_ts_ = ts; }

private:
    union Value {
        float f;
        int32_t i;
    };
    Value v_[AH_PARAM_COUNT];
    uint8_t key_[32] = {};
    uint8_t key_set_ = 0;
    uint64_t sign_ts_ = 0;
};

uint32_t crc32_ieee(const uint8_t *data, size_t n);

}  // namespace ah::mav
