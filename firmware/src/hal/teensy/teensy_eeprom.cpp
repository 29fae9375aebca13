// teensy_eeprom.cpp — see teensy_eeprom.h. EEPROM.update() only writes bytes that
// changed (flash wear); each byte write is bounded by the emulation's erase time.
#include "hal/teensy/teensy_eeprom.h"

#include <EEPROM.h>

namespace ah::hal::teensy {

size_t EepromStorage::size() const { return static_cast<size_t>(EEPROM.length()); }

bool EepromStorage::read(size_t offset, uint8_t *buf, size_t n)
{
    if (offset + n > size()) return false;
    for (size_t k = 0; k < n; ++k) buf[k] = EEPROM.read(static_cast<int>(offset + k));
    return true;
}

bool EepromStorage::write(size_t offset, const uint8_t *buf, size_t n)
{
    if (offset + n > size()) return false;
    for (size_t k = 0; k < n; ++k) EEPROM.update(static_cast<int>(offset + k), buf[k]);
    return true;
}

}  // namespace ah::hal::teensy
