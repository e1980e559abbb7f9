/* state_blob.c: the serialised form of an FMU state of the Python FMUs (front.h).

   Layout (integers little-endian):

       offset  size  content
       0       8     magic "GPTCFMU\0"
       8       4     format version (1)
       12      4     header size (96)
       16      48    the model's GUID, NUL-padded
       64      4     state machine state          (BlobFields.mode)
       68      4     1 if the last step asked to terminate
       72      8     time reached (IEEE 754 double, its bytes little-endian)
       80      8     start time
       88      8     payload size P
       96      P     the slave's own serialisation (pythonfmu's _fmu_state_to_bytes: JSON)
       96 + P  4     CRC-32 (crc32.h) of the bytes before it

   fmi2DeSerializeFMUstate accepts a blob only when its size, magic, version, GUID, payload
   size and CRC all match; fmi2_front.c then range-checks the fields and the slave checks the
   payload (bridge.py: check_state). */

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "crc32.h"
#include "front.h"

#define MAGIC "GPTCFMU"
#define VERSION 1u
#define HEADER 96u
#define GUID_FIELD 48u

static void put32(char *p, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        p[i] = (char)((v >> (8 * i)) & 0xffu);
}

static void put64(char *p, uint64_t v)
{
    for (int i = 0; i < 8; i++)
        p[i] = (char)((v >> (8 * i)) & 0xffu);
}

static uint32_t get32(const char *p)
{
    uint32_t v = 0;
    for (int i = 0; i < 4; i++)
        v |= (uint32_t)(unsigned char)p[i] << (8 * i);
    return v;
}

static uint64_t get64(const char *p)
{
    uint64_t v = 0;
    for (int i = 0; i < 8; i++)
        v |= (uint64_t)(unsigned char)p[i] << (8 * i);
    return v;
}

static void put_double(char *p, double d)
{
    uint64_t v;
    memcpy(&v, &d, sizeof v);
    put64(p, v);
}

static double get_double(const char *p)
{
    uint64_t v = get64(p);
    double d;
    memcpy(&d, &v, sizeof d);
    return d;
}

size_t blob_size(size_t payload)
{
    return HEADER + payload + 4;
}

void blob_write(char *out, const char *guid, const BlobFields *f, const char *payload,
                size_t payload_size)
{
    memset(out, 0, HEADER);
    memcpy(out, MAGIC, sizeof MAGIC);
    put32(out + 8, VERSION);
    put32(out + 12, HEADER);
    strncpy(out + 16, guid, GUID_FIELD - 1);
    put32(out + 64, (uint32_t)f->mode);
    put32(out + 68, (uint32_t)f->wants_to_terminate);
    put_double(out + 72, f->time);
    put_double(out + 80, f->start);
    put64(out + 88, (uint64_t)payload_size);
    if (payload_size)
        memcpy(out + HEADER, payload, payload_size);
    put32(out + HEADER + payload_size, crc32_of(out, HEADER + payload_size));
}

int blob_read(const char *blob, size_t size, const char *guid, BlobFields *f,
              const char **payload, size_t *payload_size, char *why, size_t nwhy)
{
    char own[GUID_FIELD];
    if (size < HEADER + 4 || memcmp(blob, MAGIC, sizeof MAGIC) != 0) {
        snprintf(why, nwhy, "%zu bytes that are not a serialised state of this FMU (no header)",
                 size);
        return 0;
    }
    if (get32(blob + 8) != VERSION || get32(blob + 12) != HEADER) {
        snprintf(why, nwhy, "a state serialised in format %u, this FMU reads format %u",
                 get32(blob + 8), VERSION);
        return 0;
    }
    memset(own, 0, sizeof own);
    strncpy(own, guid, GUID_FIELD - 1);
    if (memcmp(blob + 16, own, GUID_FIELD) != 0) {
        snprintf(why, nwhy, "a state of another model or build (GUID %.47s, this FMU's is %s)",
                 blob + 16, guid);
        return 0;
    }
    uint64_t p = get64(blob + 88);
    if (p != (uint64_t)(size - HEADER - 4)) {
        snprintf(why, nwhy, "%zu bytes where the header announces %llu", size,
                 (unsigned long long)p + HEADER + 4);
        return 0;
    }
    if (crc32_of(blob, size - 4) != get32(blob + size - 4)) {
        snprintf(why, nwhy, "a state whose checksum does not match (corrupted)");
        return 0;
    }
    f->mode = (int32_t)get32(blob + 64);
    f->wants_to_terminate = (int32_t)get32(blob + 68);
    f->time = get_double(blob + 72);
    f->start = get_double(blob + 80);
    *payload = blob + HEADER;
    *payload_size = (size_t)p;
    return 1;
}
