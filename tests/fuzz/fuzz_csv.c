/* fuzz_csv.c — the poses CSV (pcanbnn_dataset_read_csv). */
#include "fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_file("poses.csv", data, size);
    pcanbnn_dataset_t *ds = NULL;
    if (pcanbnn_dataset_read_csv(&ds, path, PCANBNN_DATASET_NO_IMAGE_CHECK)) return 0;
    for (size_t i = 0; i < pcanbnn_dataset_size(ds); i++) {
        pcanbnn_view_t v;
        if (pcanbnn_dataset_view(ds, i, &v) || !v.image) abort();
    }
    pcanbnn_dataset_destroy(ds);
    return 0;
}
