/* map_keypoints.c — the keypoint store beside a map file (MAP.kps) for `pcanbnn map`: made by `map build
 * --keypoints` and `map keypoints`, kept in step by `map add` and `map remove`, described by `map info`. */
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "map_keypoints.h"

static int exists(const char *path)
{
    struct stat sb;
    return stat(path, &sb) == 0;
}

const char *mapkp_root(const char *image_root, const char *poses_arg, char *buf, size_t size)
{
    if (image_root || !poses_arg) return image_root;
    struct stat sb;
    if (stat(poses_arg, &sb) == 0 && S_ISDIR(sb.st_mode)) return poses_arg;
    const char *slash = strrchr(poses_arg, '/');
    if (!slash) return NULL; /* a CSV in the working folder: names are relative to it */
    size_t n = (size_t)(slash - poses_arg);
    if (n == 0) n = 1; /* "/poses.csv" */
    if (n >= size) return NULL;
    memcpy(buf, poses_arg, n);
    buf[n] = '\0';
    return buf;
}

int mapkp_sidecar(const char *map_path, char *buf, size_t size)
{
    pcanbnn_status_t st = pcanbnn_kpstore_path(map_path, buf, size);
    return st ? cli_fail("map", "keypoint store path", st) : 0;
}

int mapkp_build(const char *cmd, const pcanbnn_map_t *map, const mapkp_opts_t *o, pcanbnn_kpstore_t **out)
{
    pcanbnn_status_t st = pcanbnn_kpstore_build(out, map, o->image_root, o->cap > 0 ? o->cap : PCANBNN_KEYPOINTS_DEFAULT_CAP,
                                                o->skip_missing, 0, cli_opt_quiet ? NULL : cli_progress, NULL);
    cli_progress_done();
    if (st) return cli_fail(cmd, "keypoints", st);
    return 0;
}

int mapkp_prepare(const char *cmd, const char *map_in, const pcanbnn_map_t *old_map, const mapkp_opts_t *o,
                  pcanbnn_kpstore_t **out)
{
    char side[4096];
    *out = NULL;
    if (mapkp_sidecar(map_in, side, sizeof side)) return 1;
    if (!exists(side)) return 0;
    pcanbnn_status_t st = pcanbnn_kpstore_load(out, side, old_map);
    if (st) {
        fprintf(stderr,
                "pcanbnn %s: the keypoint store %s cannot be kept in step: %s: %s\n"
                "  rebuild it with `pcanbnn map keypoints --map MAP` (or remove it)\n",
                cmd, side, pcanbnn_status_string(st), pcanbnn_last_error());
        return 1;
    }
    (void)o;
    return 0;
}

int mapkp_sync(const char *cmd, pcanbnn_kpstore_t *store, const pcanbnn_map_t *map, const mapkp_opts_t *o)
{
    pcanbnn_status_t st = pcanbnn_kpstore_sync(store, map, o->image_root, o->skip_missing, 0,
                                               cli_opt_quiet ? NULL : cli_progress, NULL);
    cli_progress_done();
    return st ? cli_fail(cmd, "keypoints", st) : 0;
}

int mapkp_save(const char *cmd, const pcanbnn_kpstore_t *store, const char *map_out)
{
    char side[4096];
    if (mapkp_sidecar(map_out, side, sizeof side)) return 1;
    pcanbnn_status_t st = pcanbnn_kpstore_save(store, side);
    if (st) return cli_fail(cmd, "saving the keypoint store", st);
    if (!cli_opt_quiet) {
        size_t n, missing;
        uint64_t nk, bytes;
        int cap;
        pcanbnn_kpstore_info(store, &n, &nk, &bytes, &cap, &missing);
        printf("keypoints:     %s: %llu keypoints of %zu images (cap %d, %.1f KB per image)", side,
               (unsigned long long)nk, n, cap, n ? (double)bytes / (double)n / 1024.0 : 0.0);
        if (missing) printf(", %zu missing", missing);
        printf("\n");
    }
    return 0;
}

void mapkp_info(const char *map_path, const pcanbnn_map_t *map, int json)
{
    char side[4096];
    if (pcanbnn_kpstore_path(map_path, side, sizeof side) || !exists(side)) {
        if (!json) printf("keypoints:     none\n");
        return;
    }
    pcanbnn_kpstore_t *s;
    pcanbnn_status_t st = pcanbnn_kpstore_load(&s, side, map);
    if (st) {
        if (!json) printf("keypoints:     %s refused: %s\n", side, pcanbnn_last_error());
        return;
    }
    size_t n, missing;
    uint64_t nk, bytes;
    int cap;
    pcanbnn_kpstore_info(s, &n, &nk, &bytes, &cap, &missing);
    if (!json)
        printf("keypoints:     %s: %llu keypoints (cap %d per image, %.1f KB per image, %zu missing)\n", side,
               (unsigned long long)nk, cap, n ? (double)bytes / (double)n / 1024.0 : 0.0, missing);
    pcanbnn_kpstore_destroy(s);
}
