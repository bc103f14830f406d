/* fuzz_kpstore.c — the keypoint store file (MAP.kps): load, info, every image and its keypoints, then save →
 * load → save must give the same bytes (fuzz_kpstore_crc: with the header and section checksums recomputed after
 * mutation). */
#include "fuzz.h"
#include "pcanbnn.h"

static void fix_crc(uint8_t *b, size_t n)
{
    if (n < 128) return;
    uint32_t ns = fuzz_get_u32(b + 24);
    if (ns > 5) ns = 5;
    if (n < 128 + (size_t)ns * 24) return;
    for (uint32_t i = 0; i < ns; i++) {
        uint8_t *e = b + 128 + 24 * i;
        uint64_t off = fuzz_get_u64(e + 8), sz = fuzz_get_u64(e + 16);
        if (off <= n && sz <= n - off) fuzz_put_u32(e + 4, fio_crc32c(0, b + off, (size_t)sz));
    }
    fuzz_put_u32(b + 124, fio_crc32c(fio_crc32c(0, b, 124), b + 128, (size_t)ns * 24));
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    uint8_t *b = fuzz_copy(data, size);
#ifdef FUZZ_FIX_CRC
    fix_crc(b, size);
#else
    (void)fix_crc;
#endif
    const char *path = fuzz_file("in.kps", b, size);
    free(b);
    pcanbnn_kpstore_t *s = NULL;
    if (pcanbnn_kpstore_load(&s, path, NULL)) return 0;
    size_t n, missing;
    uint64_t nk, bytes;
    int cap;
    pcanbnn_kpstore_info(s, &n, &nk, &bytes, &cap, &missing);
    uint64_t sum = 0;
    for (size_t i = 0; i < n; i++) {
        const char *name;
        size_t count;
        int miss;
        if (pcanbnn_kpstore_image(s, i, &name, &count, &miss) || !name) abort();
        if (count > (size_t)cap || (miss && count)) abort();
        pcanbnn_keypoints_t *kp = NULL;
        pcanbnn_status_t st = pcanbnn_kpstore_keypoints(s, i, &kp);
        if ((st == PCANBNN_OK) == (miss != 0)) abort();
        if (kp) {
            const float *xy;
            size_t c = pcanbnn_keypoints_count(kp, &xy);
            if (c != count) abort();
            for (size_t k = 0; k < 2 * c; k++)
                if (xy[k] != xy[k]) abort(); /* NaN got through */
            pcanbnn_keypoints_destroy(kp);
        }
        sum += count;
    }
    if (sum != nk) abort();
    char p1[600], p2[600];
    snprintf(p1, sizeof p1, "%s/out1.kps", fuzz_dir());
    snprintf(p2, sizeof p2, "%s/out2.kps", fuzz_dir());
    if (pcanbnn_kpstore_save(s, p1)) abort();
    pcanbnn_kpstore_t *t = NULL;
    if (pcanbnn_kpstore_load(&t, p1, NULL)) abort();
    if (pcanbnn_kpstore_save(t, p2)) abort();
    size_t l1, l2;
    char *a = NULL, *c = NULL;
    if (fio_read_file(p1, &a, &l1) || fio_read_file(p2, &c, &l2) || l1 != l2 || memcmp(a, c, l1)) abort();
    free(a);
    free(c);
    pcanbnn_kpstore_destroy(t);
    pcanbnn_kpstore_destroy(s);
    return 0;
}
