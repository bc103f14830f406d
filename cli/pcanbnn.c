/* pcanbnn.c — the CLI entry point: global options, version check, subcommand dispatch. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "cli_commands.h"

static const cli_command_t *const commands[] = {CLI_COMMAND_TABLE NULL};

static void usage(FILE *f)
{
    fprintf(f,
            "pcanbnn %s — visual self-localization from images with small overlap (PCA-NBNN)\n\n"
            "usage: pcanbnn [--backend auto|opencl|host] [--device SPEC] [--quiet] COMMAND [ARGS...]\n"
            "       pcanbnn --version | --help\n\ncommands:\n",
            pcanbnn_version_string());
    for (int i = 0; commands[i]; i++) fprintf(f, "  %-10s %s\n", commands[i]->name, commands[i]->summary);
    fprintf(f, "\n`pcanbnn COMMAND --help` describes a command.\n"
               "environment: PCANBNN_DEVICE (OpenCL device: \"P:D\" or a name substring), XDG_CACHE_HOME (kernel "
               "cache), PCANBNN_NO_KERNEL_CACHE=1\n");
}

int main(int argc, char **argv)
{
    if (pcanbnn_version_number() != PCANBNN_VERSION_NUMBER) {
        fprintf(stderr, "pcanbnn: header version %s does not match library version %s\n", PCANBNN_VERSION_STRING,
                pcanbnn_version_string());
        return 1;
    }
    int i = 1;
    for (; i < argc && argv[i][0] == '-'; i++) {
        if (!strcmp(argv[i], "--version")) {
            printf("pcanbnn %s\n", pcanbnn_version_string());
            return 0;
        } else if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            usage(stdout);
            return 0;
        } else if (!strcmp(argv[i], "--backend") && i + 1 < argc) {
            cli_opt_backend = argv[++i];
        } else if (!strcmp(argv[i], "--device") && i + 1 < argc) {
            cli_opt_device = argv[++i];
        } else if (!strcmp(argv[i], "--quiet") || !strcmp(argv[i], "-q")) {
            cli_opt_quiet = 1;
        } else {
            fprintf(stderr, "pcanbnn: unknown option '%s'\n\n", argv[i]);
            usage(stderr);
            return 2;
        }
    }
    if (i == argc) {
        usage(stderr);
        return 2;
    }
    for (int c = 0; commands[c]; c++)
        if (!strcmp(commands[c]->name, argv[i])) return commands[c]->run(argc - i, argv + i);
    fprintf(stderr, "pcanbnn: unknown command '%s' (see pcanbnn --help)\n", argv[i]);
    return 2;
}
