/* cmd_localize.c — `pcanbnn localize`: each query image against a map; the top-k map images with scores and poses,
 * one CSV line or JSON record per query; per-query latency statistics; with query poses, how the nearest-viewpoint
 * map image ranks (against chance). */
#define _GNU_SOURCE
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "localize_verify.h"
#include "map_keypoints.h"

/* from cmd_map.c */
pcanbnn_status_t mapcli_select_names(const char *poses_arg, const char *const *names, size_t n, int traversal,
                                     uint32_t **sel, size_t *n_sel, pcanbnn_map_pose_t **poses);
pcanbnn_status_t mapcli_select(const char *poses_arg, const pcanbnn_features_t *feats, int traversal,
                               uint32_t **sel, size_t *n_sel, pcanbnn_map_pose_t **poses);
pcanbnn_status_t mapcli_codec(pcanbnn_context_t *ctx, const char *path, const pcanbnn_map_t *map,
                              pcanbnn_codec_t **out);
/* from localize_shards.c: `localize --shards DIR` (a sharded map, on MPI) */
int cli_localize_shards(int argc, char **argv);

static void usage(FILE *f)
{
    fprintf(f,
            "usage: pcanbnn localize --map MAP (--features FEATS | --images DIR|LIST|CSV --model MODEL)\n"
            "       [mpirun -np N] pcanbnn localize --shards DIR --features FEATS ...  (a sharded map, on MPI)\n"
            "                        [--poses CSV|DIR] [--traversal T] [--top K] [--format csv|json] [--out FILE]\n"
            "                        [--codec CODEC] [--proposer edgeboxes|selective-search|none]\n"
            "                        [--search auto|brute|inverted|kdtree] [--probe R]\n"
            "                        [--ties expected|optimistic|pessimistic]\n"
            "                        [--part-features crop|roi] [--roi-side N] [--proposal-side N]\n"
            "                        [--rerank K [--verify vfc|ransac|none] [--keypoints FILE] [--image-root DIR]]\n"
            "                        [--pairs FILE]\n"
            "  Queries are the images of a feature file (--features), or image files run through the whole\n"
            "  pipeline frame by frame (--images: a folder, a text file with one path per line, or a poses CSV;\n"
            "  needs --model and --part-features as the map's features were made; each query's latency then\n"
            "  includes its features). One CSV line (query,image_1,score_1,rank_1,x_1,y_1,\n"
            "  heading_1,...) or JSON record per query. With --poses (the queries' poses) the summary also gives\n"
            "  the rank of each query's nearest-viewpoint map image against chance.\n"
            "  --top K        results per query (default 10)\n"
            "  --traversal T  only the queries of traversal T (needs --poses)\n"
            "  --codec        encode with this codec instead of the one embedded in the map\n"
            "  --pairs FILE   also write retrieval pairs for SfM / localization tools (hloc's pairs format):\n"
            "                 'query_name map_image_name' per line, the top K of each query, best first\n"
            "  --search, --probe  search path and probe radius R (per-code minima exact up to R, capped above)\n"
            "  --part-features  roi (default: the trunk once per frame, parts pooled from its map) or crop\n"
            "                 (each part through the network, the paper's definition); --roi-side N: the frame's\n"
            "                 longer side for the trunk (default 448); --proposal-side N: proposals on a copy of\n"
            "                 longer side N (default 320, 0 = full resolution)\n"
            "  --rerank K     re-rank the top K by geometric verification against the map's keypoint store\n"
            "                 (MAP.kps, made by `map build --keypoints` or `map keypoints`; --keypoints FILE for\n"
            "                 another): the query's SIFT once, matches with each candidate's stored keypoints,\n"
            "                 then VFC (default), RANSAC or none; the K are ordered by inliers (NBNN score breaks\n"
            "                 ties) and each result gets an inliers column. --image-root DIR: where relative query\n"
            "                 image names of a feature file are (default: the --poses data set's folder)\n"
            "  Exit status: 0 all queries answered, 3 some queries skipped (reported), 1 error, 2 usage.\n");
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}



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
static int list_images(const char *arg, char ***out, size_t *n_out)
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
            return cli_fail("localize", "--images", st);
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
            return cli_fail("localize", "--images", st);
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
    if (!v) return cli_fail("localize", "--images", PCANBNN_ERR_OUT_OF_MEMORY);
    if (n == 0) {
        fprintf(stderr, "pcanbnn localize: no images in %s\n", arg);
        free(v);
        return 1;
    }
    *out = v;
    *n_out = n;
    return 0;
}

/* Index of the map image nearest to pose q (position, heading within 90°), or −1. */
static long nearest_view(const pcanbnn_map_t *map, const pcanbnn_map_pose_t *q)
{
    long best = -1;
    double bd = INFINITY;
    for (size_t j = 0; j < pcanbnn_map_images(map); j++) {
        pcanbnn_map_pose_t p;
        if (pcanbnn_map_image(map, j, NULL, &p)) continue;
        double dh = fabs(fmod(fabs(p.heading - q->heading), 360.0));
        if (dh > 180) dh = 360 - dh;
        if (dh >= 90) continue;
        double d = hypot(p.x - q->x, p.y - q->y);
        if (d < bd) {
            bd = d;
            best = (long)j;
        }
    }
    return best;
}

static const char *map_name(void *user, size_t r, const pcanbnn_result_t *res)
{
    (void)r;
    const char *name = "";
    pcanbnn_map_image((const pcanbnn_map_t *)user, res->image, &name, NULL);
    return name;
}

/* Precomputed features: the queries answered in batches (pcanbnn_session_query_features_batch, one pass over the
 * map per batch). localize_chunk answers selected queries first .. first + LOC_BATCH − 1 that have parts; a
 * query it could not answer (ok[i] = 0) is answered alone by the caller, with its own message. */
#define LOC_BATCH 64
typedef struct {
    pcanbnn_result_t *res; /* LOC_BATCH × top */
    size_t got[LOC_BATCH];
    double rank[LOC_BATCH], t; /* rank of each query's nearest-viewpoint image (NaN: none); seconds per query */
    char ok[LOC_BATCH];
} loc_batch_t;

static long nearest_view(const pcanbnn_map_t *map, const pcanbnn_map_pose_t *q);

static void localize_chunk(loc_batch_t *b, pcanbnn_session_t *ses, pcanbnn_codec_t *codec,
                           const pcanbnn_features_t *feats, const pcanbnn_map_t *map, const uint32_t *sel,
                           size_t n_sel, size_t first, const pcanbnn_map_pose_t *qposes, long top)
{
    size_t dim = 0, m = 0;
    pcanbnn_features_info(feats, NULL, NULL, &dim);
    const uint32_t *off = pcanbnn_features_offsets(feats);
    const float *desc = pcanbnn_features_descriptors(feats);
    uint32_t part_off[LOC_BATCH + 1], rank_images[LOC_BATCH];
    size_t slot[LOC_BATCH];
    float *rows = NULL;
    memset(b->ok, 0, sizeof b->ok);
    part_off[0] = 0;
    for (size_t q = first; q < n_sel && q < first + LOC_BATCH; q++) { /* the queries with parts, in order */
        uint32_t i = sel[q], np = off[i + 1] - off[i];
        if (!np) continue;
        float *r2 = realloc(rows, ((size_t)part_off[m] + np) * dim * sizeof *rows);
        if (!r2) break;
        rows = r2;
        memcpy(rows + (size_t)part_off[m] * dim, desc + (size_t)off[i] * dim, (size_t)np * dim * sizeof *rows);
        long nv = qposes ? nearest_view(map, &qposes[q]) : -1;
        rank_images[m] = nv >= 0 ? (uint32_t)nv : UINT32_MAX;
        slot[m] = q - first;
        part_off[m + 1] = part_off[m] + np;
        m++;
    }
    pcanbnn_result_t *res = m ? malloc(m * (size_t)top * sizeof *res) : NULL;
    size_t got[LOC_BATCH];
    double rank[LOC_BATCH], t0 = cli_now_s();
    if (res && !pcanbnn_session_query_features_batch(ses, codec, res, (size_t)top, got, rows, part_off, m, dim,
                                                      rank_images, rank)) {
        b->t = (cli_now_s() - t0) / (double)m;
        for (size_t i = 0; i < m; i++) {
            memcpy(b->res + slot[i] * (size_t)top, res + i * (size_t)top, got[i] * sizeof *res);
            b->got[slot[i]] = got[i];
            b->rank[slot[i]] = rank[i];
            b->ok[slot[i]] = 1;
        }
    }
    free(res);
    free(rows);
}

static int run_localize(int argc, char **argv)
{
    const char *map_path = NULL, *feats_path = NULL, *images_arg = NULL, *model_arg = NULL, *poses_arg = NULL;
    const char *format = "csv", *out_path = NULL, *codec_path = NULL, *proposer = "edgeboxes", *search = "auto";
    const char *ties = "expected";
    const char *pairs_path = NULL; /* --pairs: hloc-style retrieval pairs */
    const char *part_features = "roi";
    const char *verify_arg = "vfc", *kps_path = NULL, *image_root = NULL;
    long rerank = 0;
    int traversal = -1, probe = -1, part_features_given = 0;
    long top = 10, roi_side = -1, proposal_side = -1;
    for (int i = 1; i < argc; i++)
        if (!strcmp(argv[i], "--shards")) return cli_localize_shards(argc, argv);
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return 0;
        }
        const char *v = cli_value("localize", argc, argv, &i);
        if (!v) return 2;
        char *end = NULL;
        if (!strcmp(a, "--map")) map_path = v;
        else if (!strcmp(a, "--features")) feats_path = v;
        else if (!strcmp(a, "--images")) images_arg = v;
        else if (!strcmp(a, "--model")) model_arg = v;
        else if (!strcmp(a, "--poses")) poses_arg = v;
        else if (!strcmp(a, "--format")) format = v;
        else if (!strcmp(a, "--out")) out_path = v;
        else if (!strcmp(a, "--codec")) codec_path = v;
        else if (!strcmp(a, "--pairs")) pairs_path = v;
        else if (!strcmp(a, "--proposer")) proposer = v;
        else if (!strcmp(a, "--search")) search = v;
        else if (!strcmp(a, "--ties")) ties = v;
        else if (!strcmp(a, "--traversal")) traversal = (int)strtol(v, &end, 10);
        else if (!strcmp(a, "--probe")) probe = (int)strtol(v, &end, 10);
        else if (!strcmp(a, "--top")) top = strtol(v, &end, 10);
        else if (!strcmp(a, "--part-features")) part_features = v, part_features_given = 1;
        else if (!strcmp(a, "--roi-side")) roi_side = strtol(v, &end, 10);
        else if (!strcmp(a, "--proposal-side")) proposal_side = strtol(v, &end, 10);
        else if (!strcmp(a, "--rerank")) rerank = strtol(v, &end, 10);
        else if (!strcmp(a, "--verify")) verify_arg = v;
        else if (!strcmp(a, "--keypoints")) kps_path = v;
        else if (!strcmp(a, "--image-root")) image_root = v;
        else {
            fprintf(stderr, "pcanbnn localize: unknown argument '%s'\n", a);
            return 2;
        }
        if (end && (*end || end == v)) {
            fprintf(stderr, "pcanbnn localize: %s: '%s' is not a number\n", a, v);
            return 2;
        }
    }
    if (!map_path || (!feats_path == !images_arg) || (images_arg && !model_arg) || top < 1 || top > 100000 ||
        (strcmp(format, "csv") && strcmp(format, "json"))) {
        fprintf(stderr, "pcanbnn localize: need --map and one of --features or --images (with --model); "
                        "--top 1..100000; --format csv or json\n");
        usage(stderr);
        return 2;
    }
    static const char *searches[] = {"auto", "brute", "inverted", "kdtree", "early"};
    static const char *tie_names[] = {"expected", "optimistic", "pessimistic"};
    int search_i = -1, ties_i = -1;
    for (int i = 0; i < 5; i++)
        if (!strcmp(search, searches[i])) search_i = i;
    for (int i = 0; i < 3; i++)
        if (!strcmp(ties, tie_names[i])) ties_i = i;
    if (search_i < 0 || ties_i < 0) {
        fprintf(stderr,
                "pcanbnn localize: --search auto|brute|inverted|kdtree|early, --ties expected|optimistic|pessimistic\n");
        return 2;
    }
    pcanbnn_verify_t verify = PCANBNN_VERIFY_VFC;
    if (rerank < 0 || rerank > 1000) {
        fprintf(stderr, "pcanbnn localize: --rerank K: 0..1000, got %ld\n", rerank);
        return 2;
    }
    if (locv_parse_verify(verify_arg, &verify)) return 2;
    /* the search returns enough results to re-rank */
    long want = top > rerank ? top : rerank;
    locv_t lv = {0};

    pcanbnn_context_t *ctx = NULL;
    pcanbnn_map_t *map = NULL;
    pcanbnn_codec_t *codec = NULL;
    pcanbnn_features_t *feats = NULL;
    pcanbnn_session_t *ses = NULL;
    uint32_t *sel = NULL;
    pcanbnn_map_pose_t *qposes = NULL;
    size_t n_sel = 0;
    FILE *out = stdout, *pairs_out = NULL;
    int rc = 0;
    pcanbnn_status_t st;
    if (part_features_given && !images_arg) {
        fprintf(stderr, "pcanbnn localize: --part-features applies to --images (a feature file's mode is fixed)\n");
        return 2;
    }
    if ((st = cli_context(&ctx))) return cli_fail("localize", "context", st);
    if ((st = pcanbnn_map_load(&map, ctx, map_path))) rc = cli_fail("localize", "--map", st);
    pcanbnn_map_info_t info;
    if (!rc) pcanbnn_map_info(map, &info);
    if (!rc && (st = mapcli_codec(ctx, codec_path, map, &codec))) rc = cli_fail("localize", "codec", st);
    if (!rc && !codec && info.method != PCANBNN_METHOD_DCNN) {
        fprintf(stderr, "pcanbnn localize: the map has no embedded codec: give --codec\n");
        rc = 1;
    }
    /* the queries: a feature file, or image files run through the whole pipeline frame by frame (in memory;
     * each query's latency then includes its features) */
    char **images = NULL;
    size_t n_images = 0, part_cap = 1;
    pcanbnn_model_t *model = NULL;
    pcanbnn_parts_t *parts = NULL;
    float *qdesc = NULL;
    int32_t *qboxes = NULL;
    if (!rc && images_arg) {
        rc = list_images(images_arg, &images, &n_images);
        int use_parts = (info.method == PCANBNN_METHOD_BODW || info.method == PCANBNN_METHOD_BODF) &&
                        strcmp(proposer, "none") != 0;
        pcanbnn_proposer_t kind = PCANBNN_PROPOSER_EDGEBOXES;
        pcanbnn_part_features_t pf = PCANBNN_PART_FEATURES_CROP;
        if (!rc && (st = pcanbnn_part_features_from_name(&pf, part_features)))
            rc = cli_fail("localize", "--part-features", st);
        if (!rc && use_parts && (st = pcanbnn_proposer_from_name(&kind, proposer)))
            rc = cli_fail("localize", "--proposer", st);
        if (!rc && (st = pcanbnn_model_open(&model, ctx, model_arg))) rc = cli_fail("localize", "--model", st);
        if (!rc && (st = pcanbnn_model_set_option(model, PCANBNN_MODEL_OPT_PART_FEATURES, pf)))
            rc = cli_fail("localize", "--part-features", st);
        if (!rc && roi_side >= 0 && (st = pcanbnn_model_set_option(model, PCANBNN_MODEL_OPT_ROI_SIDE, roi_side)))
            rc = cli_fail("localize", "--roi-side", st);
        if (!rc && use_parts && (st = pcanbnn_parts_create(&parts, kind, NULL)))
            rc = cli_fail("localize", "proposer", st);
        if (!rc && parts && proposal_side >= 0 &&
            (st = pcanbnn_parts_set_option(parts, PCANBNN_PARTS_OPT_PROPOSAL_SIDE, proposal_side)))
            rc = cli_fail("localize", "--proposal-side", st);
        if (!rc) {
            part_cap = parts ? pcanbnn_parts_max(parts) : 1;
            qdesc = malloc(part_cap * pcanbnn_model_dim(model) * sizeof *qdesc);
            qboxes = malloc(part_cap * 4 * sizeof *qboxes);
            if (!qdesc || !qboxes) rc = cli_fail("localize", "memory", PCANBNN_ERR_OUT_OF_MEMORY);
        }
        if (!rc && (st = mapcli_select_names(poses_arg, (const char *const *)images, n_images, traversal, &sel,
                                             &n_sel, &qposes)))
            rc = cli_fail("localize", "--poses", st);
    } else if (!rc) {
        if ((st = pcanbnn_features_open(&feats, feats_path))) rc = cli_fail("localize", "query features", st);
        if (!rc && (st = mapcli_select(poses_arg, feats, traversal, &sel, &n_sel, &qposes)))
            rc = cli_fail("localize", "--poses", st);
    }
    if (!rc && (st = pcanbnn_session_create(&ses, map))) rc = cli_fail("localize", "session", st);
    if (!rc && (st = pcanbnn_session_set_option(ses, PCANBNN_SESSION_OPT_SEARCH, search_i)))
        rc = cli_fail("localize", "--search", st);
    if (!rc && probe >= 0 && (st = pcanbnn_session_set_option(ses, PCANBNN_SESSION_OPT_PROBE_RADIUS, probe)))
        rc = cli_fail("localize", "--probe", st);
    if (!rc && (st = pcanbnn_session_set_option(ses, PCANBNN_SESSION_OPT_TIES, ties_i)))
        rc = cli_fail("localize", "--ties", st);
    if (!rc && out_path && !(out = fopen(out_path, "w"))) {
        fprintf(stderr, "pcanbnn localize: cannot write %s\n", out_path);
        rc = 1;
    }
    if (!rc && pairs_path && !(pairs_out = fopen(pairs_path, "w"))) {
        fprintf(stderr, "pcanbnn localize: --pairs: cannot write %s\n", pairs_path);
        rc = 1;
    }
    size_t dim = 0, n_map = pcanbnn_map_images(map ? map : NULL);
    const int json = !strcmp(format, "json");
    char root_buf[4096];
    if (!images_arg) image_root = mapkp_root(image_root, poses_arg, root_buf, sizeof root_buf);
    if (!rc) rc = locv_open(&lv, rerank, verify, map_path, kps_path, map, n_sel, image_root);
    pcanbnn_result_t *res = rc ? NULL : malloc((size_t)want * sizeof *res);
    double *lat = rc ? NULL : malloc((n_sel ? n_sel : 1) * sizeof *lat);
    double *flat = rc ? NULL : malloc((n_sel ? n_sel : 1) * sizeof *flat);
    if (!rc && (!res || !lat || !flat)) rc = cli_fail("localize", "memory", PCANBNN_ERR_OUT_OF_MEMORY);
    size_t answered = 0, failed = 0, gt_n = 0, gt_top = 0;
    double gt_rank_sum = 0;
    if (!rc) {
        const uint32_t *off = NULL;
        const float *desc = NULL;
        if (feats) {
            pcanbnn_features_info(feats, NULL, NULL, &dim);
            off = pcanbnn_features_offsets(feats);
            desc = pcanbnn_features_descriptors(feats);
        } else {
            dim = pcanbnn_model_dim(model);
        }
        cli_localize_header(out, json, qposes != NULL, top, rerank > 0);
        loc_batch_t lb;
        lb.res = feats ? malloc(LOC_BATCH * (size_t)want * sizeof *lb.res) : NULL;
        for (size_t q = 0; q < n_sel; q++) {
            int batched = 0;
            if (lb.res) {
                if (q % LOC_BATCH == 0) localize_chunk(&lb, ses, codec, feats, map, sel, n_sel, q, qposes, want);
                batched = lb.ok[q % LOC_BATCH];
            }
            uint32_t i = sel[q];
            const char *qname = feats ? pcanbnn_features_image_name(feats, i) : images[i];
            size_t got = 0, n_parts = 0;
            const float *qd = NULL;
            double t0 = cli_now_s(), tf = 0;
            if (feats) {
                n_parts = off[i + 1] - off[i];
                qd = desc + (size_t)off[i] * dim;
                if (!n_parts) {
                    fprintf(stderr, "pcanbnn localize: query '%s' skipped: no parts\n", qname);
                    failed++;
                    continue;
                }
                st = PCANBNN_OK;
            } else {
                st = pcanbnn_extract_image(model, parts, qname, qdesc, qboxes, part_cap, &n_parts, NULL);
                qd = qdesc;
                tf = cli_now_s() - t0;
            }
            if (batched) { /* answered in its batch: the latency is its share of the batch's time */
                got = lb.got[q % LOC_BATCH];
                memcpy(res, lb.res + (q % LOC_BATCH) * (size_t)want, got * sizeof *res);
            } else if (st == PCANBNN_OK) {
                st = pcanbnn_session_query_features(ses, codec, res, (size_t)want, &got, qd, n_parts, dim);
            }
            /* re-ranking (--rerank K) runs per query, after its search; its time is added to the query's */
            double tv = cli_now_s();
            if (st == PCANBNN_OK && locv_query(&lv, qname, res, got, map)) st = PCANBNN_ERR_BACKEND;
            tv = cli_now_s() - tv;
            if (got > (size_t)top) got = (size_t)top;
            double t = batched ? lb.t + (lv.k > 0 ? tv : 0.0) : cli_now_s() - t0;
            cli_progress(NULL, "localize", q + 1, n_sel);
            if (st) {
                fprintf(stderr, "pcanbnn localize: query '%s' skipped: %s: %s\n", qname, pcanbnn_status_string(st),
                        pcanbnn_last_error());
                failed++;
                continue;
            }
            flat[answered] = tf;
            lat[answered++] = t;
            cli_localize_record(out, json, qname, qposes ? &qposes[q] : NULL, res, got, top, t, feats ? -1.0 : tf,
                                rerank > 0 ? lv.ver : NULL, lv.n_ver, map_name, map);
            for (size_t r = 0; pairs_out && r < got; r++) fprintf(pairs_out, "%s %s\n", qname, map_name(map, r, &res[r]));
            if (qposes) { /* where the nearest-viewpoint map image ranks */
                long nv = nearest_view(map, &qposes[q]);
                double rk;
                if (batched) rk = nv >= 0 ? lb.rank[q % LOC_BATCH] : NAN;
                if (nv >= 0 && (batched ? !isnan(rk) : !pcanbnn_session_rank(ses, (size_t)nv, &rk))) {
                    gt_n++;
                    gt_rank_sum += rk;
                    gt_top += rk <= (double)top;
                }
            }
        }
        cli_progress_done();
        free(lb.res);
    }
    if (!rc && answered) {
        qsort(lat, answered, sizeof *lat, cmp_double);
        qsort(flat, answered, sizeof *flat, cmp_double);
        double med = answered % 2 ? lat[answered / 2] : 0.5 * (lat[answered / 2 - 1] + lat[answered / 2]);
        double fmed = answered % 2 ? flat[answered / 2] : 0.5 * (flat[answered / 2 - 1] + flat[answered / 2]);
        size_t i90 = (size_t)(0.90 * (answered - 1) + 0.5), i99 = (size_t)(0.99 * (answered - 1) + 0.5);
        double path_v = 0;
        pcanbnn_session_get_option(ses, PCANBNN_SESSION_OPT_LAST_PATH, &path_v);
        int path = (int)path_v;
        fprintf(stderr,
                "localize: %zu queries answered, %zu skipped, against %zu map images (%s search); latency "
                "median %.3f ms, p90 %.3f ms, p99 %.3f ms, max %.3f ms\n",
                answered, failed, n_map, searches[path >= 0 && path < 5 ? path : 0], 1e3 * med, 1e3 * lat[i90],
                1e3 * lat[i99], 1e3 * lat[answered - 1]);
        if (!feats)
            fprintf(stderr,
                    "localize: the latency includes each query's features (%s part features, %s): median %.1f ms, "
                    "%.2f frames/s end to end\n",
                    part_features,
                    pcanbnn_model_feature_id(model), 1e3 * fmed, med > 0 ? 1.0 / med : 0.0);
        if (gt_n)
            fprintf(stderr,
                    "localize: nearest-viewpoint map image: mean rank %.1f of %zu; in the top %ld for %.1f%% of "
                    "queries (chance %.1f%%)\n",
                    gt_rank_sum / (double)gt_n, n_map, top, 100.0 * (double)gt_top / (double)gt_n,
                    100.0 * (double)(top < (long)n_map ? (size_t)top : n_map) / (double)(n_map ? n_map : 1));
    }
    if (!rc && answered) locv_summary(&lv);
    if (!rc && failed) fprintf(stderr, "pcanbnn localize: %zu of %zu queries skipped (see above)\n", failed, n_sel);
    if (out && out != stdout) fclose(out);
    locv_close(&lv);
    if (pairs_out && fclose(pairs_out) != 0 && !rc) {
        fprintf(stderr, "pcanbnn localize: --pairs: writing %s failed\n", pairs_path);
        rc = 1;
    }
    pcanbnn_parts_destroy(parts);
    pcanbnn_model_destroy(model);
    for (size_t i = 0; i < n_images; i++) free(images[i]);
    free(images);
    free(qdesc);
    free(qboxes);
    free(flat);
    free(res);
    free(lat);
    free(sel);
    free(qposes);
    pcanbnn_session_destroy(ses);
    pcanbnn_features_destroy(feats);
    pcanbnn_codec_destroy(codec);
    pcanbnn_map_destroy(map);
    pcanbnn_context_destroy(ctx);
    if (!rc && failed) rc = 3;
    return rc;
}

const cli_command_t cli_cmd_localize = {"localize", "rank a map's images for query images or features", run_localize};
