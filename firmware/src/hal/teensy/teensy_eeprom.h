// teensy_eeprom.h — the parameter store on the Teensy 4.0's emulated EEPROM
// (1080 bytes in flash, Teensyduino EEPROM library). Thin: bytes in, bytes out.
#pragma once

#include "mavlink/storage.h"

namespace ah::hal::teensy {

class EepromStorage final : public ah::mav::Storage {
public:
    size_t size() const override;
    bool read(size_t offset, uint8_t *buf, size_t n) override;
    bool write(size_t offset, const uint8_t *buf, size_t n) override;
};

}  // namespace ah::hal::teensy
