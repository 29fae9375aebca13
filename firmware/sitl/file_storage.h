// file_storage.h — SITL: the parameter store as a file (the Teensy's EEPROM
// stand-in). Without a path it is RAM only (defaults at every start).
#pragma once

#include <cstddef>
#include <cstdint>

#include "mavlink/storage.h"

namespace ah::sitl {

class FileStorage final : public ah::mav::Storage {
public:
    static constexpr size_t kSize = 1080;  // as the Teensy 4.0's emulated EEPROM
    explicit FileStorage(const char *path) : path_(path) {}
    size_t size() const override { return kSize; }
    bool read(size_t offset, uint8_t *buf, size_t n) override;
    bool write(size_t offset, const uint8_t *buf, size_t n) override;

private:
    const char *path_;
    uint8_t ram_[kSize] = {};
};

}  // namespace ah::sitl
