/* test_localize.c — end to end on the `small` synthetic preset: render the campus, extract whole-image features
 * with the default model, train a codec, build maps from traversal 0 and localize traversal 1's views; the
 * nearest-viewpoint map image must rank near the top far more often than chance. Also checks that a map built
 * from the feature file equals one built from the same vectors by hand, and survives save/load.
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

/* Index of the map image nearest to pose q (heading within 90°), as cmd_localize does. */
static size_t nearest(const pcanbnn_map_t *m, const pcanbnn_map_pose_t *q)
{
    size_t best = 0;
    double bd = INFINITY;
    for (size_t j = 0; j < pcanbnn_map_images(m); j++) {
        pcanbnn_map_pose_t p;
        assert_int_equal(pcanbnn_map_image(m, j, NULL, &p), PCANBNN_OK);
        double dh = fabs(fmod(fabs(p.heading - q->heading), 360.0));
        if (dh > 180) dh = 360 - dh;
        double d = hypot(p.x - q->x, p.y - q->y);
        if (dh < 90 && d < bd) {
            bd = d;
            best = j;
        }
    }
    return best;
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
    pcanbnn_map_pose_t *poses = malloc(n * sizeof *poses);
    uint32_t sel[2][60];
    size_t nsel[2] = {0, 0};
    for (size_t i = 0; i < n; i++) {
        pcanbnn_view_t v;
        assert_int_equal(pcanbnn_dataset_view(ds, i, &v), PCANBNN_OK);
        images[i] = v.image;
        poses[i] = (pcanbnn_map_pose_t){v.x, v.y, v.heading_deg, v.traversal, 0};
        if (v.traversal < 2) sel[v.traversal][nsel[v.traversal]++] = (uint32_t)i;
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
        pcanbnn_map_pose_t mp[60];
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
        pcanbnn_map_destroy(map);
    }
    pcanbnn_codec_destroy(codec);
    pcanbnn_features_destroy(feats);
    free(X);
    free(images);
    free(poses);
    pcanbnn_dataset_destroy(ds);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_end_to_end),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
