/* cmd_map.c — `pcanbnn map build|add|remove|info`: maps from feature files, incremental changes, a description.
 * Also the two helpers `pcanbnn localize` shares (poses for a feature file's images; the codec of a map). */
#define _GNU_SOURCE
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli.h"
#include "map_keypoints.h"

static void usage(FILE *f)
{
    fprintf(f,
            "usage: pcanbnn map build --features FEATS --method METHOD --out MAP [--codec CODEC]\n"
            "                         [--poses CSV|DIR] [--traversal T] [--radius R] [--class-size N]\n"
            "                         [--library FEATS2 --k K] [--no-inverted]\n"
            "       pcanbnn map add --map MAP --features FEATS [--codec CODEC] [--poses CSV|DIR] [--traversal T]\n"
            "                       [--out MAP2]\n"
            "       pcanbnn map remove --map MAP (--name IMAGE ... | --names FILE | --traversal T) [--out MAP2]\n"
            "       pcanbnn map info --map MAP|SHARDS_DIR [--json]\n"
            "       pcanbnn map keypoints --map MAP [--image-root DIR] [--keypoint-cap N] [--skip-missing]\n"
            "       pcanbnn map split --map MAP --shards N --out DIR\n"
            "  split       the images split by image id into N shard maps (each with the codec) plus a manifest,\n"
            "              DIR/shards.manifest, for `localize --shards DIR` on MPI; `map build --shards N --out DIR`\n"
            "              builds straight into shards\n"
            "  METHOD: bin12/16/20, bodw12/16/20 (any 1-32 bits), dcnn, pca128/256/512, bodf (bodf128 ...).\n"
            "  --codec     the codec made by `pcanbnn train` (needed except for dcnn); it is embedded in the map, so\n"
            "              add and localize find it there\n"
            "  --poses     the data set's poses CSV (or its folder): each image's pose, matched by image path\n"
            "  --traversal only the images of this traversal (needs --poses)\n"
            "  --radius    full-library place classes: Hamming balls of radius R (default 0)\n"
            "  --class-size  N library codes per database code (partial balls, docs/algorithms.md §3.3)\n"
            "  --library   an experience library: the codes of FEATS2 (another data set or traversal), each\n"
            "              database code's place class being its K nearest library codes (--k, default 1)\n"
            "  --no-inverted  no inverted file (smaller; brute-force search only)\n"
            "  --keypoints (build, add) keep each map image's SIFT keypoints (8-bit RootSIFT) in MAP.kps beside the\n"
            "              map, for `localize --rerank`; `map keypoints` makes the store for an existing map. Once a\n"
            "              map has a store, add and remove keep it in step. Images are read from their names in the\n"
            "              feature file, under --image-root DIR (default: the --poses data set's folder);\n"
            "              --keypoint-cap N strongest per image\n"
            "              (default 1000); --skip-missing stores unreadable images as missing (reported by\n"
            "              localize) instead of failing\n"
            "  Changes are written atomically to --out (default: over MAP).\n");
}

/* ---- helpers shared with cmd_localize.c ---- */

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
                                     uint32_t **sel, size_t *n_sel, pcanbnn_map_pose_t **poses)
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
        if (st || (traversal >= 0 && v.traversal != traversal)) continue;
        (*sel)[*n_sel] = (uint32_t)i;
        (*poses)[*n_sel] = (pcanbnn_map_pose_t){v.x, v.y, v.heading_deg, v.traversal, 0};
        (*n_sel)++;
    }
    free(refs);
    pcanbnn_dataset_destroy(ds);
    return st;
}

pcanbnn_status_t mapcli_select(const char *poses_arg, const pcanbnn_features_t *feats, int traversal,
                               uint32_t **sel, size_t *n_sel, pcanbnn_map_pose_t **poses)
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

/* The codec to encode with: the file given, else the one embedded in the map, else NULL (dcnn needs none). */
pcanbnn_status_t mapcli_codec(pcanbnn_context_t *ctx, const char *path, const pcanbnn_map_t *map,
                              pcanbnn_codec_t **out)
{
    *out = NULL;
    if (path) return pcanbnn_codec_load(out, ctx, path);
    const void *data = NULL;
    size_t size = 0;
    if (map) {
        pcanbnn_status_t st = pcanbnn_map_codec(map, &data, &size);
        if (st) return st;
    }
    if (!size) return PCANBNN_OK;
    return pcanbnn_codec_load_memory(out, ctx, data, size);
}

/* ---- subcommands ---- */

typedef struct {
    const char *features, *method, *out, *codec, *poses, *library, *map, *names_file;
    int traversal, radius, class_size, k, no_inverted, json, shards, keypoints;
    mapkp_opts_t kp;
    const char *names[256];
    int n_names;
} args_t;

static int parse(args_t *a, int argc, char **argv)
{
    memset(a, 0, sizeof *a);
    a->traversal = -1;
    a->k = 1;
    for (int i = 2; i < argc; i++) {
        const char *s = argv[i];
        if (!strcmp(s, "--help") || !strcmp(s, "-h")) {
            usage(stdout);
            return 0;
        }
        if (!strcmp(s, "--no-inverted")) {
            a->no_inverted = 1;
            continue;
        }
        if (!strcmp(s, "--keypoints")) {
            a->keypoints = 1;
            continue;
        }
        if (!strcmp(s, "--skip-missing")) {
            a->kp.skip_missing = 1;
            continue;
        }
        if (!strcmp(s, "--json")) {
            a->json = 1;
            continue;
        }
        const char *v = cli_value("map", argc, argv, &i);
        if (!v) return 2;
        char *end = NULL;
        if (!strcmp(s, "--features")) a->features = v;
        else if (!strcmp(s, "--method")) a->method = v;
        else if (!strcmp(s, "--out")) a->out = v;
        else if (!strcmp(s, "--codec")) a->codec = v;
        else if (!strcmp(s, "--poses")) a->poses = v;
        else if (!strcmp(s, "--library")) a->library = v;
        else if (!strcmp(s, "--map")) a->map = v;
        else if (!strcmp(s, "--names")) a->names_file = v;
        else if (!strcmp(s, "--name")) {
            if (a->n_names == 256) {
                fprintf(stderr, "pcanbnn map: more than 256 --name; use --names FILE\n");
                return 2;
            }
            a->names[a->n_names++] = v;
        } else if (!strcmp(s, "--traversal")) a->traversal = (int)strtol(v, &end, 10);
        else if (!strcmp(s, "--radius")) a->radius = (int)strtol(v, &end, 10);
        else if (!strcmp(s, "--class-size")) a->class_size = (int)strtol(v, &end, 10);
        else if (!strcmp(s, "--k")) a->k = (int)strtol(v, &end, 10);
        else if (!strcmp(s, "--shards")) a->shards = (int)strtol(v, &end, 10);
        else if (!strcmp(s, "--image-root")) a->kp.image_root = v;
        else if (!strcmp(s, "--keypoint-cap")) a->kp.cap = (int)strtol(v, &end, 10);
        else {
            fprintf(stderr, "pcanbnn map: unknown argument '%s'\n", s);
            return 2;
        }
        if (end && (*end || end == v)) {
            fprintf(stderr, "pcanbnn map: %s: '%s' is not a number\n", s, v);
            return 2;
        }
    }
    return -1;
}

static void print_info(const pcanbnn_map_t *m, const char *path, int json)
{
    pcanbnn_map_info_t in;
    if (pcanbnn_map_info(m, &in)) return;
    char method[32];
    pcanbnn_method_format(in.method, in.param, method, sizeof method);
    const char *classes = in.library_codes ? "experience library" : in.class_size ? "partial balls" : "full-library balls";
    if (json) {
        printf("{\"map\": \"%s\", \"method\": \"%s\", \"images\": %llu, \"codes\": %llu, \"place_classes\": \"%s\", "
               "\"radius\": %u, \"class_size\": %u, \"library_k\": %u, \"library_codes\": %llu, "
               "\"class_codes\": %llu, \"inverted\": %s, \"postings\": %llu, \"bytes\": %llu, \"codec_bytes\": %llu}\n",
               path, method, (unsigned long long)in.images, (unsigned long long)in.codes, classes, in.radius,
               in.class_size, in.library_k, (unsigned long long)in.library_codes, (unsigned long long)in.class_codes,
               in.inverted ? "true" : "false", (unsigned long long)in.postings, (unsigned long long)in.bytes,
               (unsigned long long)in.codec_bytes);
        return;
    }
    printf("map:           %s\n", path);
    printf("method:        %s\n", method);
    printf("images:        %llu (%llu %s)\n", (unsigned long long)in.images, (unsigned long long)in.codes,
           in.method == PCANBNN_METHOD_BIN || in.method == PCANBNN_METHOD_BODW ? "codes" : "vectors");
    if (in.method == PCANBNN_METHOD_BIN || in.method == PCANBNN_METHOD_BODW) {
        printf("place classes: %s", classes);
        if (in.library_codes)
            printf(" (%llu codes, k = %u; %llu class codes)\n", (unsigned long long)in.library_codes, in.library_k,
                   (unsigned long long)in.class_codes);
        else if (in.class_size)
            printf(" (N^p = %u; %llu class codes)\n", in.class_size, (unsigned long long)in.class_codes);
        else
            printf(" (radius %u)\n", in.radius);
        printf("inverted file: %s", in.inverted ? "yes" : "no");
        if (in.inverted) printf(" (%llu postings)", (unsigned long long)in.postings);
        printf("\n");
    }
    printf("memory:        %llu bytes (%.1f per image)\n", (unsigned long long)in.bytes,
           in.images ? (double)in.bytes / (double)in.images : 0.0);
    printf("codec:         %s\n", in.codec_bytes ? "embedded" : "none");
    if (in.images) {
        const char *name;
        pcanbnn_map_pose_t p;
        if (!pcanbnn_map_image(m, 0, &name, &p))
            printf("first image:   %s at (%.2f, %.2f) heading %.1f, traversal %d\n", name, p.x, p.y, p.heading,
                   p.traversal);
    }
}

/* A shard manifest (file or folder): 0, or 1 after a message. */
static int print_shards(const char *path, int json)
{
    pcanbnn_shards_t *sh;
    pcanbnn_status_t st = pcanbnn_shards_open(&sh, path);
    if (st) return cli_fail("map info", "shards", st);
    uint32_t ccrc;
    uint64_t cbytes, bytes = 0;
    pcanbnn_shards_codec(sh, &ccrc, &cbytes);
    size_t n = pcanbnn_shards_count(sh);
    for (size_t i = 0; i < n; i++) {
        pcanbnn_shard_info_t in;
        if (!pcanbnn_shards_info(sh, i, &in)) bytes += in.bytes;
    }
    if (json) {
        printf("{\"shards\": \"%s\", \"method\": \"%s\", \"images\": %llu, \"count\": %zu, \"bytes\": %llu, "
               "\"codec_bytes\": %llu, \"codec_crc32c\": \"0x%08x\", \"parts\": [",
               path, pcanbnn_shards_method(sh), (unsigned long long)pcanbnn_shards_images(sh), n,
               (unsigned long long)bytes, (unsigned long long)cbytes, ccrc);
        for (size_t i = 0; i < n; i++) {
            pcanbnn_shard_info_t in;
            if (pcanbnn_shards_info(sh, i, &in)) continue;
            printf("%s{\"file\": \"%s\", \"first_image\": %llu, \"images\": %llu, \"bytes\": %llu, "
                   "\"checksum\": \"0x%08x\"}",
                   i ? ", " : "", in.file, (unsigned long long)in.first_image, (unsigned long long)in.images,
                   (unsigned long long)in.bytes, in.checksum);
        }
        printf("]}\n");
    } else {
        printf("shards:        %s\n", path);
        printf("method:        %s\n", pcanbnn_shards_method(sh));
        printf("images:        %llu in %zu shards (%llu bytes of files)\n",
               (unsigned long long)pcanbnn_shards_images(sh), n, (unsigned long long)bytes);
        printf("codec:         %s", cbytes ? "embedded in each shard" : "none");
        if (cbytes) printf(" (%llu bytes, CRC-32C 0x%08x)", (unsigned long long)cbytes, ccrc);
        printf("\n");
        for (size_t i = 0; i < n; i++) {
            pcanbnn_shard_info_t in;
            if (pcanbnn_shards_info(sh, i, &in)) continue;
            printf("shard %-7zu %s: images %llu .. %llu, %llu bytes, checksum 0x%08x\n", i, in.file,
                   (unsigned long long)in.first_image, (unsigned long long)(in.first_image + in.images - 1),
                   (unsigned long long)in.bytes, in.checksum);
        }
    }
    pcanbnn_shards_destroy(sh);
    return 0;
}

static int cmd_split(args_t *a)
{
    if (!a->map || a->shards < 1 || !a->out) {
        fprintf(stderr, "pcanbnn map split: --map, --shards N (N >= 1) and --out DIR are required\n");
        return 2;
    }
    pcanbnn_context_t *ctx = NULL;
    pcanbnn_map_t *map = NULL;
    pcanbnn_status_t st;
    int rc = 0;
    if ((st = pcanbnn_context_create(&ctx, PCANBNN_BACKEND_HOST, NULL))) return cli_fail("map split", "context", st);
    if ((st = pcanbnn_map_load(&map, ctx, a->map))) rc = cli_fail("map split", "--map", st);
    if (!rc && (st = pcanbnn_map_split(map, (size_t)a->shards, a->out))) rc = cli_fail("map split", "--out", st);
    if (!rc && !cli_opt_quiet) rc = print_shards(a->out, 0);
    pcanbnn_map_destroy(map);
    pcanbnn_context_destroy(ctx);
    return rc;
}

static int cmd_build(args_t *a)
{
    if (!a->features || !a->method || !a->out) {
        fprintf(stderr, "pcanbnn map build: --features, --method and --out are required\n");
        return 2;
    }
    pcanbnn_status_t out_st = pcanbnn_file_check_output(a->out);
    if (out_st) return cli_fail("map build", "--out", out_st);
    pcanbnn_method_t method;
    unsigned param;
    pcanbnn_status_t st = pcanbnn_method_from_name(&method, &param, a->method);
    if (st) return cli_fail("map build", "--method", st);
    pcanbnn_context_t *ctx = NULL;
    pcanbnn_features_t *feats = NULL, *lib = NULL;
    pcanbnn_codec_t *codec = NULL;
    pcanbnn_map_t *map = NULL;
    uint32_t *sel = NULL;
    pcanbnn_map_pose_t *poses = NULL;
    size_t n_sel = 0;
    int rc = 0;
    if ((st = cli_context(&ctx))) return cli_fail("map build", "context", st);
    if ((st = pcanbnn_features_open(&feats, a->features))) rc = cli_fail("map build", "--features", st);
    if (!rc && method != PCANBNN_METHOD_DCNN && !a->codec) {
        fprintf(stderr, "pcanbnn map build: method %s needs --codec\n", a->method);
        rc = 2;
    }
    if (!rc && a->codec && (st = pcanbnn_codec_load(&codec, ctx, a->codec))) rc = cli_fail("map build", "--codec", st);
    if (!rc && (st = pcanbnn_map_create(&map, ctx, method, param))) rc = cli_fail("map build", "map", st);
    if (!rc && a->radius && (st = pcanbnn_map_set_option(map, PCANBNN_MAP_OPT_RADIUS, a->radius)))
        rc = cli_fail("map build", "--radius", st);
    if (!rc && a->class_size && (st = pcanbnn_map_set_option(map, PCANBNN_MAP_OPT_CLASS_SIZE, a->class_size)))
        rc = cli_fail("map build", "--class-size", st);
    if (!rc && a->no_inverted && (st = pcanbnn_map_set_option(map, PCANBNN_MAP_OPT_INVERTED, 0)))
        rc = cli_fail("map build", "--no-inverted", st);
    if (!rc && a->library) {
        if ((st = pcanbnn_map_set_option(map, PCANBNN_MAP_OPT_LIBRARY_K, a->k))) rc = cli_fail("map build", "--k", st);
        else if ((st = pcanbnn_features_open(&lib, a->library))) rc = cli_fail("map build", "--library", st);
        else if ((st = pcanbnn_map_set_library_features(map, codec, lib))) {
            rc = cli_fail("map build", "library", st);
        }
    }
    if (!rc && (st = mapcli_select(a->poses, feats, a->traversal, &sel, &n_sel, &poses)))
        rc = cli_fail("map build", "--poses", st);
    if (!rc && n_sel == 0) {
        fprintf(stderr, "pcanbnn map build: no image selected (traversal %d)\n", a->traversal);
        rc = 1;
    }
    if (!rc && (st = pcanbnn_map_add_features(map, codec, feats, sel, n_sel, poses)))
        rc = cli_fail("map build", "adding images", st);
    if (!rc && a->codec) {
        char *bytes;
        size_t size;
        if ((st = pcanbnn_file_read(a->codec, (size_t)1 << 30, 0, &bytes, &size))) {
            rc = cli_fail("map build", "reading the codec to embed it", st);
        } else {
            if ((st = pcanbnn_map_set_codec(map, bytes, size))) rc = cli_fail("map build", "embedding the codec", st);
            free(bytes);
        }
    }
    if (!rc && a->shards > 0) {
        if ((st = pcanbnn_map_split(map, (size_t)a->shards, a->out))) rc = cli_fail("map build", "--shards", st);
        else if (!cli_opt_quiet) print_shards(a->out, 0);
    } else {
        pcanbnn_kpstore_t *kps = NULL;
        if (!rc && a->keypoints) rc = mapkp_build("map build", map, &a->kp, &kps);
        if (!rc && (st = pcanbnn_map_save(map, a->out))) rc = cli_fail("map build", "saving", st);
        if (!rc && !cli_opt_quiet) print_info(map, a->out, 0);
        if (!rc && kps) rc = mapkp_save("map build", kps, a->out);
        pcanbnn_kpstore_destroy(kps);
    }
    free(sel);
    free(poses);
    pcanbnn_map_destroy(map);
    pcanbnn_codec_destroy(codec);
    pcanbnn_features_destroy(lib);
    pcanbnn_features_destroy(feats);
    pcanbnn_context_destroy(ctx);
    return rc;
}

static int cmd_add(args_t *a)
{
    if (!a->map || !a->features) {
        fprintf(stderr, "pcanbnn map add: --map and --features are required\n");
        return 2;
    }
    pcanbnn_context_t *ctx = NULL;
    pcanbnn_map_t *map = NULL;
    pcanbnn_features_t *feats = NULL;
    pcanbnn_codec_t *codec = NULL;
    uint32_t *sel = NULL;
    pcanbnn_map_pose_t *poses = NULL;
    size_t n_sel = 0, before = 0;
    int rc = 0;
    pcanbnn_status_t st;
    if ((st = cli_context(&ctx))) return cli_fail("map add", "context", st);
    if ((st = pcanbnn_map_load(&map, ctx, a->map))) rc = cli_fail("map add", "--map", st);
    if (!rc && (st = pcanbnn_features_open(&feats, a->features))) rc = cli_fail("map add", "--features", st);
    if (!rc && (st = mapcli_codec(ctx, a->codec, map, &codec))) rc = cli_fail("map add", "codec", st);
    if (!rc && (st = mapcli_select(a->poses, feats, a->traversal, &sel, &n_sel, &poses)))
        rc = cli_fail("map add", "--poses", st);
    pcanbnn_kpstore_t *kps = NULL;
    if (!rc) rc = mapkp_prepare("map add", a->map, map, &a->kp, &kps);
    if (!rc) before = pcanbnn_map_images(map);
    if (!rc && (st = pcanbnn_map_add_features(map, codec, feats, sel, n_sel, poses)))
        rc = cli_fail("map add", "adding images", st);
    /* the store is brought in step before anything is saved, so a failure there leaves both files as they were */
    if (!rc && kps) rc = mapkp_sync("map add", kps, map, &a->kp);
    else if (!rc && a->keypoints) rc = mapkp_build("map add", map, &a->kp, &kps);
    if (!rc && (st = pcanbnn_map_save(map, a->out ? a->out : a->map))) rc = cli_fail("map add", "saving", st);
    if (!rc && !cli_opt_quiet)
        printf("map add: %zu images added, %zu in %s\n", pcanbnn_map_images(map) - before, pcanbnn_map_images(map),
               a->out ? a->out : a->map);
    if (!rc && kps) rc = mapkp_save("map add", kps, a->out ? a->out : a->map);
    pcanbnn_kpstore_destroy(kps);
    free(sel);
    free(poses);
    pcanbnn_codec_destroy(codec);
    pcanbnn_features_destroy(feats);
    pcanbnn_map_destroy(map);
    pcanbnn_context_destroy(ctx);
    return rc;
}

static int cmd_remove(args_t *a)
{
    if (!a->map || (!a->n_names && !a->names_file && a->traversal < 0)) {
        fprintf(stderr, "pcanbnn map remove: --map and one of --name, --names, --traversal are required\n");
        return 2;
    }
    pcanbnn_context_t *ctx = NULL;
    pcanbnn_map_t *map = NULL;
    int rc = 0;
    pcanbnn_status_t st;
    if ((st = cli_context(&ctx))) return cli_fail("map remove", "context", st);
    if ((st = pcanbnn_map_load(&map, ctx, a->map))) {
        pcanbnn_context_destroy(ctx);
        return cli_fail("map remove", "--map", st);
    }
    size_t n = pcanbnn_map_images(map), n_rm = 0;
    uint32_t *rm = malloc((n ? n : 1) * sizeof *rm);
    char *mark = calloc(n ? n : 1, 1);
    if (!rm || !mark) rc = cli_fail("map remove", "memory", PCANBNN_ERR_OUT_OF_MEMORY);
    for (int i = 0; !rc && i < a->n_names; i++) {
        size_t idx;
        if ((st = pcanbnn_map_find(map, a->names[i], &idx))) rc = cli_fail("map remove", "--name", st);
        else mark[idx] = 1;
    }
    if (!rc && a->names_file) {
        char *text = NULL;
        if ((st = pcanbnn_file_read(a->names_file, (size_t)256 << 20, 1, &text, NULL)))
            rc = cli_fail("map remove", "--names", st);
        size_t lineno = 0;
        for (char *line = text, *next; !rc && line && *line; line = next) {
            lineno++;
            next = strchr(line, '\n');
            if (next) *next++ = '\0';
            line[strcspn(line, "\r")] = 0;
            if (!line[0] || line[0] == '#') continue;
            size_t idx;
            if ((st = pcanbnn_map_find(map, line, &idx))) {
                fprintf(stderr, "pcanbnn map remove: %s:%zu: no image '%s' in the map\n", a->names_file, lineno, line);
                rc = 1;
            } else {
                mark[idx] = 1;
            }
        }
        free(text);
    }
    for (size_t j = 0; !rc && a->traversal >= 0 && j < n; j++) {
        pcanbnn_map_pose_t p;
        if (!pcanbnn_map_image(map, j, NULL, &p) && p.traversal == a->traversal) mark[j] = 1;
    }
    for (size_t j = 0; !rc && j < n; j++)
        if (mark[j]) rm[n_rm++] = (uint32_t)j;
    pcanbnn_kpstore_t *kps = NULL;
    if (!rc) rc = mapkp_prepare("map remove", a->map, map, &a->kp, &kps);
    if (!rc && (st = pcanbnn_map_remove(map, rm, n_rm))) rc = cli_fail("map remove", "removing", st);
    if (!rc && kps) rc = mapkp_sync("map remove", kps, map, &a->kp);
    if (!rc && (st = pcanbnn_map_save(map, a->out ? a->out : a->map))) rc = cli_fail("map remove", "saving", st);
    if (!rc && !cli_opt_quiet)
        printf("map remove: %zu images removed, %zu left in %s\n", n_rm, pcanbnn_map_images(map),
               a->out ? a->out : a->map);
    if (!rc && kps) rc = mapkp_save("map remove", kps, a->out ? a->out : a->map);
    pcanbnn_kpstore_destroy(kps);
    free(rm);
    free(mark);
    pcanbnn_map_destroy(map);
    pcanbnn_context_destroy(ctx);
    return rc;
}

static int cmd_info(args_t *a)
{
    if (!a->map) {
        fprintf(stderr, "pcanbnn map info: --map is required\n");
        return 2;
    }
    struct stat sb;
    size_t ml = strlen(a->map);
    if ((stat(a->map, &sb) == 0 && S_ISDIR(sb.st_mode)) || (ml > 9 && !strcmp(a->map + ml - 9, ".manifest")))
        return print_shards(a->map, a->json);
    pcanbnn_context_t *ctx = NULL;
    pcanbnn_map_t *map = NULL;
    pcanbnn_status_t st;
    /* the host backend: describing a map needs no device */
    if ((st = pcanbnn_context_create(&ctx, PCANBNN_BACKEND_HOST, NULL))) return cli_fail("map info", "context", st);
    if ((st = pcanbnn_map_load(&map, ctx, a->map))) {
        pcanbnn_context_destroy(ctx);
        return cli_fail("map info", "--map", st);
    }
    print_info(map, a->map, a->json);
    mapkp_info(a->map, map, a->json);
    pcanbnn_map_destroy(map);
    pcanbnn_context_destroy(ctx);
    return 0;
}

/* `map keypoints`: (re)make the keypoint store of an existing map */
static int cmd_keypoints(args_t *a)
{
    if (!a->map) {
        fprintf(stderr, "pcanbnn map keypoints: --map is required\n");
        return 2;
    }
    pcanbnn_context_t *ctx = NULL;
    pcanbnn_map_t *map = NULL;
    pcanbnn_kpstore_t *kps = NULL;
    pcanbnn_status_t st;
    int rc = 0;
    if ((st = pcanbnn_context_create(&ctx, PCANBNN_BACKEND_HOST, NULL))) return cli_fail("map keypoints", "context", st);
    if ((st = pcanbnn_map_load(&map, ctx, a->map))) rc = cli_fail("map keypoints", "--map", st);
    if (!rc) rc = mapkp_build("map keypoints", map, &a->kp, &kps);
    if (!rc) rc = mapkp_save("map keypoints", kps, a->map);
    pcanbnn_kpstore_destroy(kps);
    pcanbnn_map_destroy(map);
    pcanbnn_context_destroy(ctx);
    return rc;
}

static int run_map(int argc, char **argv)
{
    if (argc < 2 || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) {
        usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    args_t a;
    int r = parse(&a, argc, argv);
    char root_buf[4096];
    a.kp.image_root = mapkp_root(a.kp.image_root, a.poses, root_buf, sizeof root_buf);
    if (r >= 0) return r;
    if (!strcmp(argv[1], "build")) return cmd_build(&a);
    if (!strcmp(argv[1], "add")) return cmd_add(&a);
    if (!strcmp(argv[1], "remove")) return cmd_remove(&a);
    if (!strcmp(argv[1], "info")) return cmd_info(&a);
    if (!strcmp(argv[1], "split")) return cmd_split(&a);
    if (!strcmp(argv[1], "keypoints")) return cmd_keypoints(&a);
    fprintf(stderr, "pcanbnn map: unknown subcommand '%s' (build, add, remove, info, split, keypoints)\n", argv[1]);
    return 2;
}

const cli_command_t cli_cmd_map = {"map", "build, change or describe a localization map", run_map};
