/* fuzz_featfile.c — the feature file (fuzz_featfile_crc: header and section checksums recomputed, of a version 1
 * file's own table or of a container's). */
#include "fuzz.h"

#include "features/featset.h"

static void fix_crc(uint8_t *b, size_t n)
{
    if (n >= 12 && fuzz_get_u32(b + 8) != 1) {
        fuzz_fix_sectioned(b, n, 6);
        return;
    }
    if (n < 192) return;
    for (int k = 0; k < 6; k++) {
        uint8_t *e = b + 40 + 24 * k;
        uint64_t off = fuzz_get_u64(e), sz = fuzz_get_u64(e + 8);
        if (off <= n && sz <= n - off) fuzz_put_u32(e + 16, fio_crc32c(0, b + off, (size_t)sz));
    }
    fuzz_put_u32(b + 188, fio_crc32c(0, b, 188));
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    uint8_t *b = fuzz_copy(data, size);
#ifdef FUZZ_FIX_CRC
    fix_crc(b, size);
#else
    (void)fix_crc;
#endif
    const char *path = fuzz_file("in.feat", b, size);
    free(b);
    feat_set_t fs;
    if (featfile_open(path, &fs)) return 0;
    /* touch every name, box and the first dimension of every descriptor (ASan checks the bounds) */
    volatile size_t sum = strlen(fs.model) + strlen(fs.proposer);
    volatile float fsum = 0;
    for (uint32_t i = 0; i < fs.n_images; i++) {
        sum += strlen(fs.names[i]);
        for (uint32_t p = fs.off[i]; p < fs.off[i + 1]; p++) {
            sum += (size_t)(uint32_t)fs.boxes[4 * p];
            fsum += fs.desc[(size_t)p * fs.dim];
        }
    }
    (void)sum;
    (void)fsum;
    featset_free(&fs);
    return 0;
}
