/* test_localize.c — end to end on the `small` synthetic preset: render the campus, extract whole-image features
 * with the default model, train a codec, build maps from traversal 0 and localize traversal 1's views; the
 * nearest-viewpoint map image must rank near the top far more often than chance. Also checks that a map built
 * from the feature file equals one built from the same vectors by hand, and survives save/load; that the
 * localizer's image, frame and descriptor calls rank as the session does with the same descriptors; that a map
 * recording another model is refused; and the two pose rules (nearest viewpoint, relevance) on hand-made poses.
 * The model is $PCANBNN_TEST_MODEL or models/efficientnet-lite0 (`make model`); without it the test is skipped. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>

#include "support.h"

#include "cv/image_io.h"
#include "pcanbnn.h"

static pcanbnn_context_t *ctx;
static char dir[256], feats_path[300];
static const char *model;
static int have_model;

static int setup(void **state)
{
    (void)state;
    snprintf(dir, sizeof dir, "/tmp/test_localize.%ld", (long)getpid());
    model = test_model_dir(&have_model);
    return pcanbnn_context_create(&ctx, PCANBNN_BACKEND_AUTO, NULL) == PCANBNN_OK ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    pcanbnn_context_destroy(ctx);
    return test_rm_rf(dir);
}

/* Index of the map image nearest to pose q (the library's rule, heading within 90°, as `localize --poses`). */
static size_t nearest(const pcanbnn_map_t *m, const pcanbnn_pose_t *q)
{
    size_t n = pcanbnn_map_images(m), best = SIZE_MAX;
    pcanbnn_pose_t *v = malloc(n * sizeof *v);
    assert_non_null(v);
    for (size_t j = 0; j < n; j++) assert_int_equal(pcanbnn_map_image(m, j, NULL, &v[j]), PCANBNN_OK);
    assert_int_equal(pcanbnn_nearest_viewpoint(&best, q, v, n, NULL, 90.0), PCANBNN_OK);
    assert_true(best < n);
    free(v);
    return best;
}

static void assert_same_results(const pcanbnn_result_t *a, size_t na, const pcanbnn_result_t *b, size_t nb)
{
    assert_int_equal(na, nb);
    for (size_t r = 0; r < na; r++) {
        assert_int_equal(a[r].image, b[r].image);
        assert_true(a[r].score == b[r].score);
        assert_true(a[r].rank == b[r].rank);
    }
}

/* The localizer on a binary map (model without parts, the map's embedded codec): image file, frame and
 * descriptors give what the session gives for the descriptors pcanbnn_extract_image makes of the same image. */
static void check_localizer(pcanbnn_map_t *map, pcanbnn_codec_t *codec, const char *const *images,
                            const uint32_t *queries, size_t n_queries)
{
    pcanbnn_model_t *mdl;
    assert_int_equal(pcanbnn_model_open(&mdl, ctx, model), PCANBNN_OK);
    pcanbnn_localizer_t *loc;
    assert_int_equal(pcanbnn_localizer_create(&loc, map, mdl, NULL, NULL), PCANBNN_OK);
    assert_non_null(pcanbnn_localizer_codec(loc)); /* the map's own */
    pcanbnn_session_t *ref;
    assert_int_equal(pcanbnn_session_create(&ref, map), PCANBNN_OK);
    size_t dim = pcanbnn_model_dim(mdl);
    float *desc = malloc(dim * sizeof *desc);
    for (size_t q = 0; q < n_queries && q < 4; q++) {
        const char *img = images[queries[q]];
        pcanbnn_result_t a[5], b[5], c[5], d[5];
        size_t na, nb, nc, nd, np;
        int32_t box[4];
        assert_int_equal(pcanbnn_extract_image(mdl, NULL, img, desc, box, 1, &np, NULL), PCANBNN_OK);
        assert_int_equal(np, 1);
        assert_int_equal(pcanbnn_session_query_features(ref, codec, a, 5, &na, desc, np, dim), PCANBNN_OK);
        assert_int_equal(pcanbnn_localizer_query_image(loc, b, 5, &nb, img), PCANBNN_OK);
        assert_same_results(a, na, b, nb);
        pcanbnn_localize_stats_t st;
        assert_int_equal(pcanbnn_localizer_stats(loc, &st), PCANBNN_OK);
        assert_int_equal(st.parts, 1);
        assert_true(st.seconds_features > 0);
        double r1, r2;
        assert_int_equal(pcanbnn_session_rank(ref, a[0].image, &r1), PCANBNN_OK);
        assert_int_equal(pcanbnn_session_rank(pcanbnn_localizer_session(loc), a[0].image, &r2), PCANBNN_OK);
        assert_true(r1 == r2);
        assert_int_equal(pcanbnn_localizer_query_descriptors(loc, c, 5, &nc, desc, np, dim), PCANBNN_OK);
        assert_same_results(a, na, c, nc);
        /* the same pixels as a BGR frame */
        uint8_t *rgb;
        int w, h;
        assert_int_equal(cvio_read_image(img, 3, &rgb, &w, &h), PCANBNN_OK);
        for (size_t p = 0; p < (size_t)w * h; p++) {
            uint8_t t = rgb[3 * p];
            rgb[3 * p] = rgb[3 * p + 2];
            rgb[3 * p + 2] = t;
        }
        assert_int_equal(pcanbnn_localizer_query_frame(loc, d, 5, &nd, rgb, w, h, (size_t)w * 3), PCANBNN_OK);
        assert_same_results(a, na, d, nd);
        free(rgb);
    }
    /* an unreadable image fails naming it; the localizer stays usable */
    pcanbnn_result_t r[5];
    size_t nr;
    assert_int_not_equal(pcanbnn_localizer_query_image(loc, r, 5, &nr, "/nonexistent/x.png"), PCANBNN_OK);
    assert_non_null(strstr(pcanbnn_last_error(), "/nonexistent/x.png"));
    pcanbnn_localizer_destroy(loc);
    /* descriptors only: no model, image calls refused */
    assert_int_equal(pcanbnn_localizer_create(&loc, map, NULL, NULL, codec), PCANBNN_OK);
    assert_int_equal(pcanbnn_localizer_query_image(loc, r, 5, &nr, images[queries[0]]), PCANBNN_ERR_INVALID_ARGUMENT);
    pcanbnn_localizer_destroy(loc);

    /* the map records the model: accepted; another part mode or manifest: refused, naming both */
    pcanbnn_model_identity_t id, other;
    assert_int_equal(pcanbnn_model_identity(mdl, NULL, &id), PCANBNN_OK);
    assert_true(id.manifest_crc32c != 0);
    assert_int_equal(id.part_features, 0);
    assert_string_equal(id.proposer, "whole-image");
    assert_int_equal(pcanbnn_map_set_model(map, &id), PCANBNN_OK);
    assert_int_equal(pcanbnn_localizer_create(&loc, map, mdl, NULL, NULL), PCANBNN_OK);
    pcanbnn_localizer_destroy(loc);
    other = id;
    other.part_features = 1;
    other.roi_side = 448;
    assert_int_equal(pcanbnn_map_set_model(map, &other), PCANBNN_OK);
    assert_int_equal(pcanbnn_localizer_create(&loc, map, mdl, NULL, NULL), PCANBNN_ERR_INVALID_ARGUMENT);
    assert_non_null(strstr(pcanbnn_last_error(), "roi part features, side 448"));
    assert_non_null(strstr(pcanbnn_last_error(), "another part mode"));
    other = id;
    other.manifest_crc32c ^= 1;
    assert_int_equal(pcanbnn_map_set_model(map, &other), PCANBNN_OK);
    assert_int_equal(pcanbnn_localizer_create(&loc, map, mdl, NULL, NULL), PCANBNN_ERR_INVALID_ARGUMENT);
    assert_non_null(strstr(pcanbnn_last_error(), "another manifest"));
    /* the manifest checksum without loading the model, from a name */
    pcanbnn_model_identity_t res = id;
    res.manifest_crc32c = 0;
    assert_int_equal(pcanbnn_model_identity_resolve(&res, model), PCANBNN_OK);
    assert_int_equal(res.manifest_crc32c, id.manifest_crc32c);
    snprintf(res.name, sizeof res.name, "some-other-model");
    assert_int_equal(pcanbnn_model_identity_resolve(&res, model), PCANBNN_ERR_INVALID_ARGUMENT);
    assert_int_equal(pcanbnn_map_set_model(map, NULL), PCANBNN_OK);
    free(desc);
    pcanbnn_session_destroy(ref);
    pcanbnn_model_destroy(mdl);
}

static void test_end_to_end(void **state)
{
    (void)state;
    if (!have_model) {
        print_message("no model at %s (make model): skipping\n", model);
        skip();
    }
    pcanbnn_synth_options_t so;
    pcanbnn_synth_options_init(&so, PCANBNN_SYNTH_SMALL);
    assert_int_equal(pcanbnn_synth(dir, &so), PCANBNN_OK);
    char csv[300];
    snprintf(csv, sizeof csv, "%s/poses.csv", dir);
    pcanbnn_dataset_t *ds;
    assert_int_equal(pcanbnn_dataset_read_csv(&ds, csv, 0), PCANBNN_OK);
    size_t n = pcanbnn_dataset_size(ds);
    assert_int_equal(n, 60);
    const char **images = malloc(n * sizeof *images);
    pcanbnn_pose_t *poses = malloc(n * sizeof *poses);
    uint32_t sel[2][60];
    size_t nsel[2] = {0, 0};
    for (size_t i = 0; i < n; i++) {
        pcanbnn_view_t v;
        assert_int_equal(pcanbnn_dataset_view(ds, i, &v), PCANBNN_OK);
        images[i] = v.image;
        poses[i] = v.pose;
        if (v.pose.traversal < 2) sel[v.pose.traversal][nsel[v.pose.traversal]++] = (uint32_t)i;
    }
    /* whole-image features (part 0 is all that bin/pca/dcnn use) */
    pcanbnn_model_t *mdl;
    assert_int_equal(pcanbnn_model_open(&mdl, ctx, model), PCANBNN_OK);
    snprintf(feats_path, sizeof feats_path, "%s/small.feat", dir);
    assert_int_equal(pcanbnn_extract_features(mdl, NULL, NULL, images, n, feats_path, NULL, NULL, NULL), PCANBNN_OK);
    pcanbnn_model_destroy(mdl);
    pcanbnn_features_t *feats;
    assert_int_equal(pcanbnn_features_open(&feats, feats_path), PCANBNN_OK);
    size_t D;
    pcanbnn_features_info(feats, NULL, NULL, &D);
    /* what the feature file knows of its model: the name and the part mode, no manifest checksum */
    pcanbnn_model_identity_t fid;
    assert_int_equal(pcanbnn_features_identity(feats, &fid), PCANBNN_OK);
    assert_int_equal(fid.part_features, 0);
    assert_int_equal(fid.roi_side, 0);
    assert_int_equal(fid.manifest_crc32c, 0);
    assert_string_equal(fid.proposer, "whole-image");
    /* codec trained on the map traversal's features */
    const float *desc = pcanbnn_features_descriptors(feats);
    const uint32_t *off = pcanbnn_features_offsets(feats);
    float *X = malloc(nsel[0] * D * sizeof *X);
    for (size_t i = 0; i < nsel[0]; i++) memcpy(X + i * D, desc + (size_t)off[sel[0][i]] * D, D * sizeof *X);
    pcanbnn_codec_t *codec;
    assert_int_equal(pcanbnn_codec_train(&codec, ctx, X, nsel[0], D, 16, 16, PCANBNN_BINARIZER_ITQ, 1,
                                         PCANBNN_PROJECT_L2_BEFORE | PCANBNN_PROJECT_L2_AFTER),
                     PCANBNN_OK);
    static const struct {
        pcanbnn_method_t method;
        unsigned param;
    } methods[] = {{PCANBNN_METHOD_DCNN, 0}, {PCANBNN_METHOD_PCA, 16}, {PCANBNN_METHOD_BIN, 16}};
    for (int mi = 0; mi < 3; mi++) {
        pcanbnn_map_t *map;
        assert_int_equal(pcanbnn_map_create(&map, ctx, methods[mi].method, methods[mi].param), PCANBNN_OK);
        pcanbnn_pose_t mp[60];
        for (size_t i = 0; i < nsel[0]; i++) mp[i] = poses[sel[0][i]];
        assert_int_equal(pcanbnn_map_add_features(map, codec, feats, sel[0], nsel[0], mp), PCANBNN_OK);
        assert_int_equal(pcanbnn_map_images(map), nsel[0]);
        const char *name;
        assert_int_equal(pcanbnn_map_image(map, 3, &name, NULL), PCANBNN_OK);
        assert_string_equal(name, images[sel[0][3]]);
        /* through a file, as the CLI does */
        char mpath[320];
        snprintf(mpath, sizeof mpath, "%s/m%d.map", dir, mi);
        assert_int_equal(pcanbnn_map_save(map, mpath), PCANBNN_OK);
        pcanbnn_map_destroy(map);
        assert_int_equal(pcanbnn_map_load(&map, ctx, mpath), PCANBNN_OK);
        pcanbnn_session_t *s;
        assert_int_equal(pcanbnn_session_create(&s, map), PCANBNN_OK);
        double rank_sum = 0;
        int top3 = 0;
        for (size_t q = 0; q < nsel[1]; q++) {
            uint32_t i = sel[1][q];
            pcanbnn_result_t res[3];
            size_t got;
            assert_int_equal(pcanbnn_session_query_features(s, codec, res, 3, &got, desc + (size_t)off[i] * D,
                                                            off[i + 1] - off[i], D),
                             PCANBNN_OK);
            assert_int_equal(got, 3);
            double rk;
            assert_int_equal(pcanbnn_session_rank(s, nearest(map, &poses[i]), &rk), PCANBNN_OK);
            rank_sum += rk;
            top3 += rk <= 3;
        }
        double mean = rank_sum / nsel[1], chance = (nsel[0] + 1) / 2.0;
        print_message("method %d: nearest-viewpoint image mean rank %.2f (chance %.1f), top-3 %d of %zu (chance "
                      "%.1f)\n",
                      mi, mean, chance, top3, nsel[1], 3.0 * nsel[1] / nsel[0]);
        /* far better than chance: the mean rank well below chance, and the top 3 at least 1.5 times as often */
        assert_true(mean < 0.75 * chance);
        assert_true(top3 >= 1.5 * 3.0 * nsel[1] / nsel[0]);
        pcanbnn_session_destroy(s);
        if (methods[mi].method == PCANBNN_METHOD_BIN) {
            /* the localizer finds the codec in the map */
            pcanbnn_map_destroy(map);
            assert_int_equal(pcanbnn_map_load(&map, ctx, mpath), PCANBNN_OK);
            pcanbnn_localizer_t *none;
            assert_int_equal(pcanbnn_localizer_create(&none, map, NULL, NULL, NULL), PCANBNN_ERR_INVALID_ARGUMENT);
            assert_non_null(strstr(pcanbnn_last_error(), "needs a codec"));
            void *cbytes = NULL;
            size_t csize = 0;
            snprintf(mpath, sizeof mpath, "%s/c.codec", dir);
            assert_int_equal(pcanbnn_codec_save(codec, mpath), PCANBNN_OK);
            cbytes = test_slurp(mpath, &csize);
            assert_int_equal(pcanbnn_map_set_codec(map, cbytes, csize), PCANBNN_OK);
            free(cbytes);
            check_localizer(map, codec, images, sel[1], nsel[1]);
        }
        pcanbnn_map_destroy(map);
    }
    pcanbnn_codec_destroy(codec);
    pcanbnn_features_destroy(feats);
    free(X);
    free(images);
    free(poses);
    pcanbnn_dataset_destroy(ds);
}

/* The two pose rules on hand-made poses. */
static void test_rules(void **state)
{
    (void)state;
    const pcanbnn_pose_t v[] = {
        {10, 0, 0, 0, 0},   /* 0: 10 m east, same heading */
        {1, 0, 120, 0, 0},  /* 1: nearest, but turned by 120° */
        {0, 5, 80, 1, 0},   /* 2: 5 m, turned by 80° (< 90) */
        {0, -5, -80, 1, 0}, /* 3: 5 m too (a tie with 2: the lower index wins) */
        {3, 4, 359, 0, 0},  /* 4: 5 m, heading 359 = -1°: but index 2 comes first */
    };
    const pcanbnn_pose_t q = {0, 0, 0, 0, 0};
    size_t j = 99;
    assert_int_equal(pcanbnn_nearest_viewpoint(&j, &q, v, 5, NULL, 90.0), PCANBNN_OK);
    assert_int_equal(j, 2);
    const uint8_t not2[] = {1, 1, 0, 1, 1};
    assert_int_equal(pcanbnn_nearest_viewpoint(&j, &q, v, 5, not2, 90.0), PCANBNN_OK);
    assert_int_equal(j, 3);
    assert_int_equal(pcanbnn_nearest_viewpoint(&j, &q, v, 5, NULL, 30.0), PCANBNN_OK);
    assert_int_equal(j, 4); /* only 0 and 4 within 30°; 4 is nearer */
    assert_int_equal(pcanbnn_nearest_viewpoint(&j, &q, v, 5, NULL, 150.0), PCANBNN_OK);
    assert_int_equal(j, 1);
    const uint8_t only1[] = {0, 1, 0, 0, 0};
    assert_int_equal(pcanbnn_nearest_viewpoint(&j, &q, v, 5, only1, 90.0), PCANBNN_OK);
    assert_true(j == SIZE_MAX); /* none qualifies */
    assert_int_equal(pcanbnn_nearest_viewpoint(&j, &q, v, 0, NULL, 90.0), PCANBNN_OK);
    assert_true(j == SIZE_MAX);
    assert_int_equal(pcanbnn_nearest_viewpoint(&j, &q, v, 5, NULL, 0.0), PCANBNN_ERR_INVALID_ARGUMENT);
    assert_int_equal(pcanbnn_nearest_viewpoint(NULL, &q, v, 5, NULL, 90.0), PCANBNN_ERR_INVALID_ARGUMENT);
    /* relevance: within the distance (inclusive), and the heading when a tolerance is given */
    assert_int_equal(pcanbnn_view_relevant(&q, &v[2], 5.0, 0), 1);
    assert_int_equal(pcanbnn_view_relevant(&q, &v[2], 4.99, 0), 0);
    assert_int_equal(pcanbnn_view_relevant(&q, &v[2], 5.0, 80.0), 1);
    assert_int_equal(pcanbnn_view_relevant(&q, &v[2], 5.0, 79.0), 0);
    assert_int_equal(pcanbnn_view_relevant(&q, &v[4], 5.0, 1.0), 1); /* 359° is 1° away */
    assert_int_equal(pcanbnn_view_relevant(&q, &v[1], 25.0, 90.0), 0);
    assert_int_equal(pcanbnn_view_relevant(&q, &v[1], 25.0, -1.0), 1); /* positions only */
    assert_int_equal(pcanbnn_view_relevant(NULL, &v[1], 25.0, 0), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rules),
        cmocka_unit_test(test_end_to_end),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
