// file_storage.cpp — see file_storage.h. Writes go to a temporary file renamed over
// the store, so a killed SITL never leaves half an image (the CRC would catch it anyway).
#include "file_storage.h"

#include <cstdio>
#include <cstring>

namespace ah::sitl {

bool FileStorage::read(size_t offset, uint8_t *buf, size_t n)
{
    if (offset + n > kSize) return false;
    if (path_ == nullptr) {
        std::memcpy(buf, ram_ + offset, n);
        return true;
    }
    std::FILE *f = std::fopen(path_, "rb");
    if (f == nullptr) return false;
    uint8_t img[kSize] = {};
    const size_t got = std::fread(img, 1, kSize, f);
    std::fclose(f);
    if (got < offset + n) return false;
    std::memcpy(buf, img + offset, n);
    return true;
}

bool FileStorage::write(size_t offset, const uint8_t *buf, size_t n)
{
    if (offset + n > kSize) return false;
    if (path_ == nullptr) {
        std::memcpy(ram_ + offset, buf, n);
        return true;
    }
    uint8_t img[kSize] = {};
    if (std::FILE *f = std::fopen(path_, "rb")) {
        (void)std::fread(img, 1, kSize, f);
        std::fclose(f);
    }
    std::memcpy(img + offset, buf, n);
    char tmp[4096];
    std::snprintf(tmp, sizeof tmp, "%s.tmp", path_);
    std::FILE *f = std::fopen(tmp, "wb");
    if (f == nullptr) return false;
    const bool ok = std::fwrite(img, 1, kSize, f) == kSize;
    std::fclose(f);
    return ok && std::rename(tmp, path_) == 0;
}

}  // namespace ah::sitl
