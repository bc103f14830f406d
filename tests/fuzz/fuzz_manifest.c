/* fuzz_manifest.c — the model manifest (cnn_manifest_parse, what cnn_manifest_read runs on the file's text). */
#include "fuzz.h"

#include "cnn/manifest.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    (void)fuzz_dir();
    /* the reader hands the parser a NUL-terminated text without inner NULs (fio_read_text) */
    if (memchr(data, 0, size)) return 0;
    char *t = malloc(size + 1);
    if (!t) abort();
    memcpy(t, data, size);
    t[size] = '\0';
    cnn_manifest_t m;
    (void)cnn_manifest_parse(t, size, "fuzz/manifest", &m);
    free(t);
    return 0;
}
