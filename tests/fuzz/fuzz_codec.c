/* fuzz_codec.c — the codec file, from memory, then one vector encoded (fuzz_codec_crc: the checksums recomputed,
 * of a version 1 file's header and payload, else of a container's header and sections). */
#include "fuzz.h"

static void fix_crc(uint8_t *b, size_t n)
{
    if (n < 128) return;
    if (fuzz_get_u32(b + 8) != 1) {
        fuzz_fix_sectioned(b, n, 4);
        return;
    }
    fuzz_put_u32(b + 80, fio_crc32c(0, b + 128, n - 128));
    fuzz_put_u32(b + 124, fio_crc32c(0, b, 124));
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static pcanbnn_context_t *ctx;
    if (!ctx && pcanbnn_context_create(&ctx, PCANBNN_BACKEND_HOST, NULL)) abort();
    (void)fuzz_dir();
    uint8_t *b = fuzz_copy(data, size);
#ifdef FUZZ_FIX_CRC
    fix_crc(b, size);
#else
    (void)fix_crc;
#endif
    pcanbnn_codec_t *c = NULL;
    pcanbnn_status_t st = pcanbnn_codec_load_memory(&c, ctx, b, size);
    free(b);
    if (st) return 0;
    size_t D = 0, d = 0;
    unsigned bits = 0;
    pcanbnn_codec_info(c, &D, &d, &bits, NULL, NULL);
    float *x = calloc(D, sizeof *x);
    if (!x) abort();
    for (size_t i = 0; i < D; i++) x[i] = (float)(i % 7) - 3.0f;
    uint64_t code[2] = {0, 0};
    if (pcanbnn_codec_encode(c, code, x, 1)) pcanbnn_clear_error();
    free(x);
    pcanbnn_codec_destroy(c);
    return 0;
}
