/* select.c — which images of a feature file (or of a list of image names) a command uses, and their poses, from
 * a data set's poses CSV: shared by `map build|add`, `localize` and the MPI front end (declared in cli.h). */
#define _GNU_SOURCE
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"

typedef struct {
    const char *image;
    size_t index;
} name_ref_t;

static int cmp_ref(const void *a, const void *b)
{
    return strcmp(((const name_ref_t *)a)->image, ((const name_ref_t *)b)->image);
}

/* Images of `feats` to use and their poses: with poses_arg (a CSV or a folder with poses.csv), every image must
 * have a pose, matched by its path; traversal ≥ 0 keeps that traversal only. Without poses_arg every image is
 * used and *poses is NULL. Caller frees *sel and *poses. */
pcanbnn_status_t mapcli_select_names(const char *poses_arg, const char *const *names, size_t n, int traversal,
                                     uint32_t **sel, size_t *n_sel, pcanbnn_pose_t **poses)
{
    *sel = malloc((n ? n : 1) * sizeof **sel);
    *poses = NULL;
    *n_sel = 0;
    if (!*sel) return PCANBNN_ERR_OUT_OF_MEMORY;
    if (!poses_arg) {
        if (traversal >= 0) {
            fprintf(stderr, "pcanbnn: --traversal needs --poses (traversals come from the data set)\n");
            return PCANBNN_ERR_INVALID_ARGUMENT;
        }
        for (size_t i = 0; i < n; i++) (*sel)[i] = (uint32_t)i;
        *n_sel = n;
        return PCANBNN_OK;
    }
    char csv[4096];
    struct stat sb;
    if (stat(poses_arg, &sb) == 0 && S_ISDIR(sb.st_mode)) snprintf(csv, sizeof csv, "%s/poses.csv", poses_arg);
    else snprintf(csv, sizeof csv, "%s", poses_arg);
    pcanbnn_dataset_t *ds;
    pcanbnn_status_t st = pcanbnn_dataset_read_csv(&ds, csv, PCANBNN_DATASET_NO_IMAGE_CHECK);
    if (st) return st;
    size_t nv = pcanbnn_dataset_size(ds);
    name_ref_t *refs = malloc((nv ? nv : 1) * sizeof *refs);
    *poses = malloc((n ? n : 1) * sizeof **poses);
    if (!refs || !*poses) {
        free(refs);
        pcanbnn_dataset_destroy(ds);
        return PCANBNN_ERR_OUT_OF_MEMORY;
    }
    for (size_t i = 0; i < nv && !st; i++) {
        pcanbnn_view_t v;
        st = pcanbnn_dataset_view(ds, i, &v);
        refs[i].image = v.image;
        refs[i].index = i;
    }
    qsort(refs, nv, sizeof *refs, cmp_ref);
    for (size_t i = 0; i < n && !st; i++) {
        name_ref_t key = {names[i], 0};
        name_ref_t *hit = bsearch(&key, refs, nv, sizeof *refs, cmp_ref);
        if (!hit) {
            fprintf(stderr, "pcanbnn: image '%s' has no pose in %s\n", key.image, csv);
            st = PCANBNN_ERR_NOT_FOUND;
            break;
        }
        pcanbnn_view_t v;
        st = pcanbnn_dataset_view(ds, hit->index, &v);
        if (st || (traversal >= 0 && v.pose.traversal != traversal)) continue;
        (*sel)[*n_sel] = (uint32_t)i;
        (*poses)[*n_sel] = v.pose;
        (*n_sel)++;
    }
    free(refs);
    pcanbnn_dataset_destroy(ds);
    return st;
}

pcanbnn_status_t mapcli_select(const char *poses_arg, const pcanbnn_features_t *feats, int traversal,
                               uint32_t **sel, size_t *n_sel, pcanbnn_pose_t **poses)
{
    size_t n = 0;
    pcanbnn_features_info(feats, &n, NULL, NULL);
    const char **names = malloc((n ? n : 1) * sizeof *names);
    if (!names) return PCANBNN_ERR_OUT_OF_MEMORY;
    for (size_t i = 0; i < n; i++) names[i] = pcanbnn_features_image_name(feats, i);
    pcanbnn_status_t st = mapcli_select_names(poses_arg, names, n, traversal, sel, n_sel, poses);
    free(names);
    return st;
}
