/* fuzz_image_header.c — the image header sniffer behind the pixel cap (cvio_header_size, cvio_check_image). */
#include "fuzz.h"

#include "cv/image_io.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    uint64_t w = 0, h = 0;
    (void)cvio_header_size(data, size, &w, &h);
    const char *path = fuzz_file("image", data, size < 65536 ? size : 65536);
    (void)cvio_check_image(path);
    return 0;
}
