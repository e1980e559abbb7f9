/* crc32.h: CRC-32 (IEEE 802.3, the polynomial of zlib and PNG) of a byte buffer, the checksum
   of the serialised FMU states of the front library (fmu_front/state_blob.c) and of the C chain
   plant (cplant_fmu/cchainplant.c).  Header-only, so that each FMU's sources carry it. */

#ifndef GPTC_CRC32_H
#define GPTC_CRC32_H

#include <stddef.h>
#include <stdint.h>

static inline uint32_t crc32_of(const void *data, size_t n)
{
    const unsigned char *p = (const unsigned char *)data;
    uint32_t crc = 0xffffffffu;
    for (size_t i = 0; i < n; i++) {
        crc ^= p[i];
        for (int k = 0; k < 8; k++)
            crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
    }
    return crc ^ 0xffffffffu;
}

#endif
