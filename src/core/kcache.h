/* kcache.h — the kernel binary cache's entry format and folder rule, without OpenCL (internal; also reached
 * by the fuzz target tests/fuzz/fuzz_kcache.c; no OpenCL needed, so it is core code).
 *
 * Entry: 32-byte header (magic "PCNBCLB1", u64 key, u64 binary size, u32 CRC-32C of the binary, u32 zero), then
 * the binary. Folder: the cache is only used in a folder the user owns that nobody else can write to (created
 * 0700): a CRC is not authentication, and a planted binary would reach the OpenCL driver. */
#ifndef PCANBNN_CORE_KCACHE_H
#define PCANBNN_CORE_KCACHE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define CLC_HEADER 32
/* Check an entry's bytes against `key`: NULL when usable (the binary is data[CLC_HEADER, size)), else why not. */
const char *clc_entry_check(const uint8_t *data, size_t size, uint64_t key);
/* Fill the 32-byte header of an entry for `bin` (size bytes). */
void clc_entry_header(uint8_t hdr[CLC_HEADER], uint64_t key, const uint8_t *bin, size_t size);
/* Create `dir` (parents 0755 as needed, the folder itself 0700) and check that it may hold the cache: a real
 * folder (not a symlink) owned by this user, not writable by group or others. NULL when fine, else why not. */
const char *clc_dir_prepare(const char *dir, int create);

#ifdef __cplusplus
}
#endif

#endif
