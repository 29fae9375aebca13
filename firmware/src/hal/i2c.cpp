// i2c.cpp — the portable part of the I2C HAL.
#include "hal/i2c.h"

namespace ah::hal {

const char *i2c_status_name(I2cStatus s)
{
    switch (s) {
    case I2cStatus::ok: return "ok";
    case I2cStatus::nak: return "nak";
    case I2cStatus::timeout: return "timeout";
    case I2cStatus::bus_stuck: return "bus_stuck";
    case I2cStatus::bad_arg: return "bad_arg";
    }
    return "unknown";
}

}  // namespace ah::hal
