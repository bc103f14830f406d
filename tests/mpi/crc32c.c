/* crc32c.c — print a file's CRC-32C as 0x%08x (the MPI tests rewrite shard manifests with it). */
#include <stdio.h>
#include <stdlib.h>

#include "core/fileio.h"

int main(int argc, char **argv)
{
    char *data;
    size_t len;
    if (argc != 2 || fio_read_file(argv[1], &data, &len)) return 1;
    printf("0x%08x\n", fio_crc32c(0, data, len));
    free(data);
    return 0;
}
