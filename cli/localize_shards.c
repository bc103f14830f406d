/* localize_shards.c — `pcanbnn localize --shards DIR ...`: localization against a sharded map on MPI.
 * build/pcanbnn links no MPI, so that it needs none at run time: here it executes build/pcanbnn-mpi (found beside
 * its own executable, or on PATH) with the same options, before anything else has happened, so under mpirun each
 * rank's process becomes pcanbnn-mpi before it initialises MPI. pcanbnn-mpi is the same CLI with the MPI front end
 * linked in (cli/mpi/), which then defines cli_mpi_localize. */
#define _GNU_SOURCE
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"

int cli_localize_shards(int argc, char **argv)
{
    if (cli_mpi_localize) return cli_mpi_localize(argc, argv);
    char self[PATH_MAX], path[PATH_MAX + 16];
    ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
    char **args = calloc((size_t)argc + 8, sizeof *args);
    if (!args) return cli_fail("localize", "memory", PCANBNN_ERR_OUT_OF_MEMORY);
    int a = 0;
    args[a++] = "pcanbnn-mpi";
    args[a++] = "--backend";
    args[a++] = (char *)cli_opt_backend;
    if (cli_opt_device) {
        args[a++] = "--device";
        args[a++] = (char *)cli_opt_device;
    }
    if (cli_opt_quiet) args[a++] = "--quiet";
    for (int i = 0; i < argc; i++) args[a++] = argv[i];
    args[a] = NULL;
    fflush(NULL);
    if (n > 0) {
        self[n] = '\0';
        char *slash = strrchr(self, '/');
        if (slash) {
            *slash = '\0';
            snprintf(path, sizeof path, "%s/pcanbnn-mpi", self);
            execv(path, args);
        }
    }
    execvp("pcanbnn-mpi", args);
    fprintf(stderr,
            "pcanbnn localize: --shards needs the MPI build (pcanbnn-mpi beside pcanbnn or on PATH): %s; build it "
            "with Open MPI installed (openmpi-bin, libopenmpi-dev)\n",
            strerror(errno));
    free(args);
    return 1;
}
