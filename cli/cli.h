/* cli.h — shared pieces of the thin CLI: the subcommand table entry, a progress renderer and small helpers.
 * No algorithm lives in the CLI: it parses arguments, calls the public API and prints. */
#ifndef PCANBNN_CLI_H
#define PCANBNN_CLI_H

#include <stdint.h>
#include <stdio.h>

#include "pcanbnn.h"

/* One subcommand: `pcanbnn NAME ARGS...`. run() gets argv with argv[0] = NAME; returns the exit code. */
typedef struct cli_command {
    const char *name;
    const char *summary; /* one line for `pcanbnn --help` */
    int (*run)(int argc, char **argv);
} cli_command_t;

/* A pcanbnn_progress_fn that draws a bar with ETA on a TTY (stderr) and plain lines otherwise
 * (about every 10 %). Pass NULL as `user`. Call cli_progress_done() after the work finishes. */
int cli_progress(void *user, const char *stage, uint64_t done, uint64_t total);
void cli_progress_done(void);

/* Print "pcanbnn NAME: <what>: <status text>: <detail>" to stderr and return exit code 1. */
int cli_fail(const char *cmd, const char *what, pcanbnn_status_t st);

/* Write s as a JSON string literal (quotes, escapes for '"', '\\' and control characters). */
void cli_json_string(FILE *f, const char *s);

/* In a "--name value" loop at argv[*i]: the value after it (advancing *i), or NULL after printing
 * "pcanbnn CMD: 'NAME' needs a value (or is unknown)" when none follows. */
const char *cli_value(const char *cmd, int argc, char **argv, int *i);

/* --l2 both|before|after|none → PCANBNN_PROJECT_L2_* flags; -1 (after a message naming cmd) otherwise. */
int cli_parse_l2(const char *cmd, const char *value, unsigned *flags);

/* Make a context from the global options (--backend, --device) that pcanbnn.c parsed. */
pcanbnn_status_t cli_context(pcanbnn_context_t **out);

/* Global options set by pcanbnn.c before a subcommand runs. */
extern const char *cli_opt_backend; /* "auto" (default), "opencl", "host" */
extern const char *cli_opt_device;  /* NULL or a device spec */
extern int cli_opt_quiet;

/* ---- localize output (localize_out.c), shared by the one-machine and MPI front ends ---- */
double cli_now_s(void); /* monotonic seconds */
/* s as a CSV field (quoted when it holds ',', '"' or a newline) */
void cli_csv_str(FILE *o, const char *s);
/* The name of result r (res = that result) */
typedef const char *(*cli_result_name_fn)(void *user, size_t r, const pcanbnn_result_t *res);
/* The CSV header line (nothing for JSON); with_inliers adds an inliers_R column after each result. */
void cli_localize_header(FILE *out, int json, int with_pose, long top, int with_inliers);
/* One query's line or record: got results of top; qpose may be NULL; features_s < 0 leaves "features_ms" out.
 * ver (NULL: no re-ranking) holds the verification of the first k_verified results (localize --rerank). */
void cli_localize_record(FILE *out, int json, const char *qname, const pcanbnn_map_pose_t *qpose,
                         const pcanbnn_result_t *res, size_t got, long top, double latency_s, double features_s,
                         const pcanbnn_verified_t *ver, size_t k_verified, cli_result_name_fn name, void *user);

#endif
