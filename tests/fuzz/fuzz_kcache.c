/* fuzz_kcache.c — a kernel-cache entry (core/kcache.h), the check the loader runs before any byte reaches the
 * OpenCL driver (fuzz_kcache_crc: key, size and checksum fixed up, so the header's other fields are reached). */
#include "fuzz.h"

#include "core/kcache.h"

#define KEY 0x0123456789abcdefull

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    (void)fuzz_dir();
    uint8_t *b = fuzz_copy(data, size);
#ifdef FUZZ_FIX_CRC
    if (size >= CLC_HEADER && size > CLC_HEADER && data[0] & 1) {
        uint8_t hdr[CLC_HEADER];
        clc_entry_header(hdr, KEY, b + CLC_HEADER, size - CLC_HEADER);
        memcpy(b + 8, hdr + 8, 20); /* key, size, crc; magic and reserved stay as mutated */
    }
#endif
    const char *why = clc_entry_check(b, size, KEY);
    if (!why) {
        /* accepted: the binary must be exactly what the header describes */
        uint64_t n = fuzz_get_u64(b + 16);
        if (n != size - CLC_HEADER || fio_crc32c(0, b + CLC_HEADER, (size_t)n) != fuzz_get_u32(b + 24)) abort();
    }
    free(b);
    return 0;
}
