/* test_container.c — the sectioned container (core/container.h): round trip from a file and from memory, the
 * exact layout, and each class of damage refused with a message that names the file and the section. */
#define _GNU_SOURCE
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>

#include "support.h"

#include "core/bytes.h"
#include "core/container.h"
#include "core/error.h"
#include "core/fileio.h"
#include "pcanbnn/core.h"

static char dir[256];

static const char *tmp_path(const char *name)
{
    static char buf[4][512];
    static int k;
    k = (k + 1) % 4;
    snprintf(buf[k], sizeof buf[k], "%s/%s", dir, name);
    return buf[k];
}

/* a format of three known ids (1, 2 and 5) */
static const char *const names[6] = {NULL, "alpha", "beta", NULL, NULL, "epsilon"};
static const ctr_format_t fmt = {"PCNBTEST", "test", 1, 2, names, 5};

static uint8_t fixed[CTR_FIXED_BYTES];
static uint8_t alpha[100], epsilon[3];
static float beta[37];

static void fill(void)
{
    for (size_t i = 0; i < sizeof alpha; i++) alpha[i] = (uint8_t)(i * 7 + 1);
    for (size_t i = 0; i < 37; i++) beta[i] = (float)i * 0.5f - 3.0f;
    memcpy(epsilon, "ab", 3);
    for (size_t i = 0; i < CTR_FIXED_BYTES; i++) fixed[i] = (uint8_t)(200 - i);
}

/* Save the three sections, return the file's bytes. */
static uint8_t *save_good(size_t *n)
{
    fill();
    ctr_section_t s[3] = {{1, alpha, sizeof alpha}, {2, beta, sizeof beta}, {5, epsilon, sizeof epsilon}};
    assert_int_equal(ctr_save(tmp_path("good.ctr"), &fmt, 2, fixed, s, 3), PCANBNN_OK);
    uint8_t *b = test_slurp(tmp_path("good.ctr"), n);
    assert_int_equal(*n, ctr_file_size(s, 3));
    return b;
}

/* Check bytes as a container named "bad.ctr"; on failure the message must name it (and `want`, if given). */
static pcanbnn_status_t check(const uint8_t *b, size_t n, const char *want)
{
    ctr_view_t v;
    pcanbnn_status_t st = ctr_open(&v, &fmt, "bad.ctr", b, n, NULL);
    if (st) {
        const char *msg = pcanbnn_last_error();
        if (!strstr(msg, "bad.ctr")) fail_msg("message '%s' does not name the file", msg);
        if (want && !strstr(msg, want)) fail_msg("message '%s' lacks '%s'", msg, want);
    }
    return st;
}

static void fix_header_crc(uint8_t *b)
{
    uint32_t ns = get_u32(b + 20);
    put_u32(b + 124, fio_crc32c(fio_crc32c(0, b, 124), b + 128, (size_t)ns * 24));
}

static void test_round_trip(void **state)
{
    (void)state;
    size_t n;
    uint8_t *b = save_good(&n);
    /* the layout: header, three entries (200 bytes, padded to 256), sections at 256, 384 and 576 */
    assert_memory_equal(b, "PCNBTEST", 8);
    assert_int_equal(get_u32(b + 8), 2);
    assert_int_equal(get_u32(b + 12), CTR_ENDIAN);
    assert_int_equal(get_u32(b + 16), 128);
    assert_int_equal(get_u32(b + 20), 3);
    assert_int_equal(get_u64(b + 24), n);
    assert_memory_equal(b + 32, fixed, CTR_FIXED_BYTES);
    uint64_t want_off[3] = {256, 384, 576};
    for (int i = 0; i < 3; i++) assert_int_equal(get_u64(b + 128 + 24 * i + 8), want_off[i]);
    assert_int_equal(n, 640);
    /* from memory: every section where the table says, with its bytes */
    ctr_view_t v;
    assert_int_equal(ctr_open(&v, &fmt, "good.ctr", b, n, NULL), PCANBNN_OK);
    assert_int_equal(v.version, 2);
    assert_int_equal(v.n_sections, 3);
    assert_memory_equal(v.fixed, fixed, CTR_FIXED_BYTES);
    uint64_t sz;
    const uint8_t *p = ctr_find(&v, 2, &sz);
    assert_non_null(p);
    assert_int_equal(sz, sizeof beta);
    assert_int_equal((uintptr_t)(p - b) % CTR_ALIGN, 0);
    assert_memory_equal(p, beta, sizeof beta);
    assert_null(ctr_find(&v, 3, &sz));
    assert_int_equal(sz, 0);
    const uint8_t *q = NULL;
    assert_int_equal(ctr_require(&v, 5, 3, &q), PCANBNN_OK);
    assert_string_equal((const char *)q, "ab");
    assert_int_equal(ctr_require(&v, 5, 4, &q), PCANBNN_ERR_FORMAT);
    assert_non_null(strstr(pcanbnn_last_error(), "section 5 (epsilon)"));
    assert_int_equal(ctr_require(&v, 4, 0, &q), PCANBNN_ERR_FORMAT);
    assert_non_null(strstr(pcanbnn_last_error(), "missing"));
    static const uint32_t all[3] = {1, 2, 5}, two[2] = {1, 2};
    assert_int_equal(ctr_expect_only(&v, all, 3), PCANBNN_OK);
    assert_int_equal(ctr_expect_only(&v, two, 2), PCANBNN_ERR_FORMAT);
    assert_non_null(strstr(pcanbnn_last_error(), "section 5 (epsilon) does not belong"));
    /* from a memory map, through the same call; and one thread or several give the same answer */
    fio_map_t f;
    assert_int_equal(fio_map_open(&f, tmp_path("good.ctr")), PCANBNN_OK);
    pcanbnn_context_t *ctx = NULL;
    assert_int_equal(pcanbnn_context_create(&ctx, PCANBNN_BACKEND_HOST, NULL), PCANBNN_OK);
    assert_int_equal(ctr_open(&v, &fmt, "good.ctr", f.data, f.size, ctx), PCANBNN_OK);
    assert_memory_equal(ctr_find(&v, 1, NULL), alpha, sizeof alpha);
    pcanbnn_context_destroy(ctx);
    fio_map_close(&f);
    /* saving again gives the same bytes; an empty section is allowed */
    ctr_section_t s[3] = {{1, alpha, sizeof alpha}, {2, beta, sizeof beta}, {5, epsilon, sizeof epsilon}};
    assert_int_equal(ctr_save(tmp_path("again.ctr"), &fmt, 2, fixed, s, 3), PCANBNN_OK);
    test_files_equal(tmp_path("good.ctr"), tmp_path("again.ctr"));
    ctr_section_t e[1] = {{2, NULL, 0}};
    assert_int_equal(ctr_save(tmp_path("empty.ctr"), &fmt, 1, fixed, e, 1), PCANBNN_OK);
    size_t ne;
    uint8_t *be = test_slurp(tmp_path("empty.ctr"), &ne);
    assert_int_equal(ne, 192);
    assert_int_equal(check(be, ne, NULL), PCANBNN_OK);
    free(be);
    free(b);
}

static void test_bad_arguments(void **state)
{
    (void)state;
    fill();
    ctr_section_t unknown[1] = {{3, alpha, 1}}, order[2] = {{2, beta, 4}, {1, alpha, 4}}, nodata[1] = {{1, NULL, 4}};
    assert_int_equal(ctr_save(tmp_path("x.ctr"), &fmt, 1, fixed, unknown, 1), PCANBNN_ERR_INVALID_ARGUMENT);
    assert_int_equal(ctr_save(tmp_path("x.ctr"), &fmt, 1, fixed, order, 2), PCANBNN_ERR_INVALID_ARGUMENT);
    assert_int_equal(ctr_save(tmp_path("x.ctr"), &fmt, 1, fixed, nodata, 1), PCANBNN_ERR_INVALID_ARGUMENT);
    assert_int_equal(ctr_save(tmp_path("x.ctr"), &fmt, 1, fixed, unknown, 0), PCANBNN_ERR_INVALID_ARGUMENT);
    assert_int_equal(access(tmp_path("x.ctr"), F_OK), -1);
}

/* each class of damage, each refused with its own status and a message naming what is wrong */
static void test_damage_classes(void **state)
{
    (void)state;
    size_t n;
    uint8_t *b = save_good(&n);
    uint8_t *c = malloc(n + 128);
    assert_int_equal(check(b, n, NULL), PCANBNN_OK);
#define FRESH() memcpy(c, b, n)
    /* magic */
    FRESH();
    c[3] ^= 1;
    assert_int_equal(check(c, n, "bad magic"), PCANBNN_ERR_FORMAT);
    assert_int_equal(check(c, 5, "bad magic"), PCANBNN_ERR_FORMAT);
    /* version, with or without a matching header CRC */
    FRESH();
    put_u32(c + 8, 3);
    assert_int_equal(check(c, n, "version 3"), PCANBNN_ERR_VERSION);
    fix_header_crc(c);
    assert_int_equal(check(c, n, "version 3"), PCANBNN_ERR_VERSION);
    put_u32(c + 8, 0);
    fix_header_crc(c);
    assert_int_equal(check(c, n, "version 0"), PCANBNN_ERR_VERSION);
    /* endian mark, header size, section count (CRC made to match) */
    FRESH();
    put_u32(c + 12, 0x04030201u);
    fix_header_crc(c);
    assert_int_equal(check(c, n, "byte order"), PCANBNN_ERR_FORMAT);
    FRESH();
    put_u32(c + 16, 192);
    fix_header_crc(c);
    assert_int_equal(check(c, n, "header_size"), PCANBNN_ERR_FORMAT);
    FRESH();
    put_u32(c + 20, 0);
    fix_header_crc(c);
    assert_int_equal(check(c, n, "'sections'"), PCANBNN_ERR_FORMAT);
    put_u32(c + 20, 6);
    fix_header_crc(c);
    assert_int_equal(check(c, n, "'sections'"), PCANBNN_ERR_FORMAT);
    /* header CRC: a byte of the fixed block, of the table, or the CRC itself */
    size_t hpos[3] = {40, 128 + 24 + 4, 125};
    for (int i = 0; i < 3; i++) {
        FRESH();
        c[hpos[i]] ^= 0x10;
        assert_int_equal(check(c, n, "checksum mismatch in the header"), PCANBNN_ERR_CHECKSUM);
    }
    /* section CRC: one byte of each section */
    const char *sec_msg[3] = {"section 1 (alpha): checksum", "section 2 (beta): checksum",
                              "section 5 (epsilon): checksum"};
    for (int i = 0; i < 3; i++) {
        FRESH();
        c[get_u64(b + 128 + 24 * i + 8) + 1] ^= 0x01;
        assert_int_equal(check(c, n, sec_msg[i]), PCANBNN_ERR_CHECKSUM);
    }
    /* truncated: anywhere, in the header, in the table, in a section; and trailing bytes */
    size_t cuts[] = {0, 11, 12, 127, 128, 150, 255, 300, n - 64, n - 1};
    for (size_t i = 0; i < sizeof cuts / sizeof cuts[0]; i++) {
        pcanbnn_status_t st = check(b, cuts[i], cuts[i] >= 12 ? "truncated" : "bad magic");
        assert_int_equal(st, PCANBNN_ERR_FORMAT);
    }
    FRESH();
    memset(c + n, 0, 64);
    assert_int_equal(check(c, n + 64, "trailing bytes"), PCANBNN_ERR_FORMAT);
    /* a section out of range (past the end; size wrapping past 2^64), CRCs made to match the header */
    FRESH();
    put_u64(c + 128 + 24 * 2 + 8, n); /* epsilon starts at the end of the file */
    fix_header_crc(c);
    assert_int_equal(check(c, n, "section 5 (epsilon): offset"), PCANBNN_ERR_FORMAT);
    assert_non_null(strstr(pcanbnn_last_error(), "outside the file"));
    FRESH();
    put_u64(c + 128 + 24 * 1 + 16, UINT64_MAX - 100);
    fix_header_crc(c);
    assert_int_equal(check(c, n, "outside the file"), PCANBNN_ERR_FORMAT);
    /* overlapping sections: beta moved onto alpha; alpha moved onto the table */
    FRESH();
    put_u64(c + 128 + 24 * 1 + 8, 256);
    fix_header_crc(c);
    assert_int_equal(check(c, n, "section 2 (beta): offset 256 overlaps alpha"), PCANBNN_ERR_FORMAT);
    FRESH();
    put_u64(c + 128 + 8, 192);
    fix_header_crc(c);
    assert_int_equal(check(c, n, "overlaps the header and section table"), PCANBNN_ERR_FORMAT);
    /* misaligned, unknown id, ids out of order */
    FRESH();
    put_u64(c + 128 + 24 * 2 + 8, 580);
    fix_header_crc(c);
    assert_int_equal(check(c, n, "not a multiple of 64"), PCANBNN_ERR_FORMAT);
    FRESH();
    put_u32(c + 128 + 24 * 2, 4);
    fix_header_crc(c);
    assert_int_equal(check(c, n, "unknown section id 4"), PCANBNN_ERR_FORMAT);
    FRESH();
    put_u32(c + 128, 2);
    put_u32(c + 128 + 24, 1);
    fix_header_crc(c);
    assert_int_equal(check(c, n, "out of order"), PCANBNN_ERR_FORMAT);
    /* padding: before a section, and after the last */
    FRESH();
    c[256 - 1] = 1;
    assert_int_equal(check(c, n, "padding byte at offset 255 before section 1 (alpha)"), PCANBNN_ERR_FORMAT);
    FRESH();
    c[n - 1] = 1;
    assert_int_equal(check(c, n, "after the last section"), PCANBNN_ERR_FORMAT);
    /* one flipped bit anywhere is refused */
    for (size_t pos = 0; pos < n; pos++) {
        FRESH();
        c[pos] ^= (uint8_t)(1u << (pos % 8));
        assert_int_not_equal(check(c, n, NULL), PCANBNN_OK);
    }
#undef FRESH
    free(c);
    free(b);
}

/* a failed save leaves the old file as it was, and no temporary file behind */
static void test_failed_save_keeps_old_file(void **state)
{
    (void)state;
    size_t n;
    uint8_t *b = save_good(&n);
    ctr_section_t bad[1] = {{1, NULL, 8}};
    assert_int_equal(ctr_save(tmp_path("good.ctr"), &fmt, 2, fixed, bad, 1), PCANBNN_ERR_INVALID_ARGUMENT);
    size_t m;
    uint8_t *after = test_slurp(tmp_path("good.ctr"), &m);
    assert_int_equal(m, n);
    assert_memory_equal(after, b, n);
    assert_int_equal(mkdir(tmp_path("adir"), 0700), 0);
    ctr_section_t s[1] = {{1, alpha, sizeof alpha}};
    assert_int_not_equal(ctr_save(tmp_path("adir"), &fmt, 2, fixed, s, 1), PCANBNN_OK);
    assert_int_not_equal(ctr_save(tmp_path("no/such/dir/x.ctr"), &fmt, 2, fixed, s, 1), PCANBNN_OK);
    free(after);
    free(b);
}

int main(void)
{
    struct stat sb;
    snprintf(dir, sizeof dir, "%s/test_container.XXXXXX",
             stat("/dev/shm", &sb) == 0 && S_ISDIR(sb.st_mode) ? "/dev/shm" : "/tmp");
    if (!mkdtemp(dir)) return 1;
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_bad_arguments),
        cmocka_unit_test(test_damage_classes),
        cmocka_unit_test(test_failed_save_keeps_old_file),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    if (test_rm_rf(dir)) return 1;
    return rc;
}
