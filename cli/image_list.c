/* image_list.c — the query images of `localize --images`: a folder (its image files, sorted), a poses CSV (its
 * images), or a text file with one path per line. */
#define _GNU_SOURCE
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include "cli.h"

static int has_image_ext(const char *n)
{
    const char *e = strrchr(n, '.');
    if (!e) return 0;
    static const char *ext[] = {".png", ".jpg", ".jpeg", ".ppm", ".pgm", ".bmp", ".tif", ".tiff"};
    for (size_t i = 0; i < sizeof ext / sizeof ext[0]; i++)
        if (!strcasecmp(e, ext[i])) return 1;
    return 0;
}

static int cmp_str(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

/* Image paths from a folder (sorted), a poses CSV, or a list file (one path per line). */
int cli_list_images(const char *cmd, const char *arg, char ***out, size_t *n_out)
{
    size_t n = 0, cap = 64;
    char **v = malloc(cap * sizeof *v);
    struct stat sb;
    if (!v) return -1;
    size_t la = strlen(arg);
    if (stat(arg, &sb) == 0 && S_ISDIR(sb.st_mode)) {
        DIR *d = opendir(arg);
        struct dirent *e;
        while (d && (e = readdir(d))) {
            if (e->d_name[0] == '.' || !has_image_ext(e->d_name)) continue;
            if (n == cap) v = realloc(v, (cap *= 2) * sizeof *v);
            if (!v) break;
            v[n] = malloc(la + strlen(e->d_name) + 2);
            sprintf(v[n++], "%s/%s", arg, e->d_name);
        }
        if (d) closedir(d);
        if (v) qsort(v, n, sizeof *v, cmp_str);
    } else if (la > 4 && !strcasecmp(arg + la - 4, ".csv")) {
        pcanbnn_dataset_t *ds;
        pcanbnn_status_t st = pcanbnn_dataset_read_csv(&ds, arg, PCANBNN_DATASET_NO_IMAGE_CHECK);
        if (st) {
            free(v);
            return cli_fail(cmd, "--images", st);
        }
        for (size_t i = 0; i < pcanbnn_dataset_size(ds) && v; i++) {
            pcanbnn_view_t view;
            if (pcanbnn_dataset_view(ds, i, &view)) continue;
            if (n == cap) v = realloc(v, (cap *= 2) * sizeof *v);
            if (v) v[n++] = strdup(view.image);
        }
        pcanbnn_dataset_destroy(ds);
    } else {
        char *text = NULL;
        pcanbnn_status_t st = pcanbnn_file_read(arg, (size_t)256 << 20, 1, &text, NULL);
        if (st) {
            free(v);
            return cli_fail(cmd, "--images", st);
        }
        for (char *line = text, *next; v && line && *line; line = next) {
            next = strchr(line, '\n');
            if (next) *next++ = '\0';
            line[strcspn(line, "\r")] = 0;
            if (!line[0] || line[0] == '#') continue;
            if (n == cap) v = realloc(v, (cap *= 2) * sizeof *v);
            if (v) v[n++] = strdup(line);
        }
        free(text);
    }
    if (!v) return cli_fail(cmd, "--images", PCANBNN_ERR_OUT_OF_MEMORY);
    if (n == 0) {
        fprintf(stderr, "pcanbnn %s: no images in %s\n", cmd, arg);
        free(v);
        return 1;
    }
    *out = v;
    *n_out = n;
    return 0;
}
