/* fuzz_world.c — a synthetic world file (world.json, worldfile_read); fuzz_world_crc recomputes the
 * "checksum" member after mutation. */
#include "fuzz.h"

#include "synth/worldfile.h"

static void fix_crc(uint8_t *b, size_t n)
{
    static const char key[] = "\"checksum\": \"crc32c:";
    size_t kl = sizeof key - 1;
    for (size_t i = 0; i + kl + 8 <= n; i++) {
        if (memcmp(b + i, key, kl)) continue;
        size_t ls = i;
        while (ls > 0 && b[ls - 1] != '\n') ls--;
        char hex[9];
        snprintf(hex, sizeof hex, "%08x", fio_crc32c(0, b, ls));
        memcpy(b + i + kl, hex, 8);
        return;
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    uint8_t *b = fuzz_copy(data, size);
#ifdef FUZZ_FIX_CRC
    fix_crc(b, size);
#else
    (void)fix_crc;
#endif
    const char *path = fuzz_file("world.json", b, size);
    free(b);
    syn_params_t p;
    (void)worldfile_read(path, &p);
    return 0;
}
