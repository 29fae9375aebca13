// storage.h — non-volatile bytes for the parameter image: EEPROM on the Teensy
// (hal/teensy/eeprom_storage.cpp), a file in SITL, RAM in tests. Every call is
// bounded (no waiting on hardware beyond one write) and reports failure.
#pragma once

#include <cstddef>
#include <cstdint>

namespace ah::mav {

class Storage {
public:
    virtual size_t size() const = 0;
    virtual bool read(size_t offset, uint8_t *buf, size_t n) = 0;
    virtual bool write(size_t offset, const uint8_t *buf, size_t n) = 0;

protected:
    ~Storage() = default;
};

}  // namespace ah::mav
