/* test_synth_overlap.c — the true overlap on hand-built worlds whose answer is known (docs/synthetic-campus.md):
 * a flat textured ground alone, where a camera stepping forward sees exactly the ground points the pinhole
 * model says (computed here independently, sample by sample); a wall between two cameras facing each other,
 * which hides everything one sees from the other; and the plain cases (itself 1, facing away 0, turned by the
 * whole field of view 0). Sky never counts; ground counts like any surface. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "support.h"

#include "synth/overlap.h"
#include "synth/raycast.h"
#include "synth/world.h"

enum { W = 64, H = 48 };

/* An empty world (ground only) with the overlap grid W × H and a 40° field of view; wall = 1 adds a wall
 * 1 m thick, 30 m high and 200 m long across the x axis at x = 9.5 .. 10.5. */
static syn_world_t *hand_world(int wall)
{
    syn_world_t *w = calloc(1, sizeof *w);
    assert_non_null(w);
    w->p.fov_deg = 40.0;
    w->p.cam_z = 1.6;
    w->p.width = W, w->p.height = H;
    w->p.ov_width = W, w->p.ov_height = H;
    w->extent = 120.0f;
    if (wall) {
        w->obj = calloc(1, sizeof *w->obj);
        assert_non_null(w->obj);
        world_make_box(&w->obj[0], 10.0, 0.0, 0.5, 100.0, 0.0, 0.0, 30.0);
        w->obj[0].mat = MAT_WALL;
        w->n_obj = 1;
    }
    assert_int_equal(world_index(w), 0);
    return w;
}

static void hand_free(syn_world_t *w)
{
    free(w->obj);
    free(w->cell_off);
    free(w->cell_obj);
    free(w);
}

/* True overlap of pose a with pose b, and the number of a's non-sky samples. */
static double overlap(const syn_world_t *w, double ax, double ay, double ah, double bx, double by, double bh,
                      size_t *n_points)
{
    rc_scratch_t sc;
    assert_int_equal(rc_scratch_init(&sc, w), PCANBNN_OK);
    float *pts = malloc((size_t)W * H * 3 * sizeof *pts);
    assert_non_null(pts);
    syn_pose_t a = {ax, ay, ah, 0, 0}, b = {bx, by, bh, 0, 0};
    size_t n = 0;
    overlap_points(w, &sc, &a, pts, &n);
    size_t seen = overlap_visible(w, &sc, &b, pts, n);
    free(pts);
    rc_scratch_free(&sc);
    if (n_points) *n_points = n;
    return n ? (double)seen / (double)n : 0.0;
}

/* The same answer from the pinhole model alone, for a at the origin looking along +x and b at (d, e) looking the
 * same way, on the ground-only world or (wall = 1) with the wall's west face at x = 9.5: sample (i, j) of a sees
 * the ground point X = h / s_j ahead (s_j > 0 below the horizon), Y = −x_i · X to the left (x_i, s_j its
 * normalised image coordinates), or the wall's face at X = 9.5 when the ground point lies beyond it; b sees the
 * point iff it is ahead of b and projects into b's image. Both cameras are on the same side of the wall, and
 * nothing else stands on the ground, so nothing hides a point from b. *below = a's non-sky samples. */
static size_t pinhole_expected(double d, double e, int wall, size_t *below)
{
    double f = 0.5 * W / tan(20.0 * 3.14159265358979323846 / 180.0), h = 1.6;
    size_t n = 0, seen = 0;
    for (int i = 0; i < W; i++)
        for (int j = 0; j < H; j++) {
            double xr = (i + 0.5 - 0.5 * W) / f, s = (j + 0.5 - 0.5 * H) / f; /* s > 0: below the horizon */
            double X, Z;                                                       /* Z: height above the camera */
            if (s > 0 && (!wall || h / s < 9.5)) X = h / s, Z = -h;
            else if (wall) X = 9.5, Z = -s * 9.5;
            else continue; /* sky */
            n++;
            double Y = -xr * X;
            double Xb = X - d, Yb = Y - e;
            if (Xb <= 1e-3) continue;
            double u = f * (-Yb) / Xb + 0.5 * W, v = -f * Z / Xb + 0.5 * H;
            if (u >= 0 && u < W && v >= 0 && v < H) seen++;
        }
    *below = n;
    return seen;
}

static void check_pinhole(const syn_world_t *w, double d, double e, int wall)
{
    size_t n = 0, below = 0, want = pinhole_expected(d, e, wall, &below);
    double got = overlap(w, 0, 0, 0, d, e, 0, &n);
    assert_int_equal(n, below);
    /* float coordinates may put a sample on a frustum edge on the other side: allow two */
    if (fabs(got * (double)n - (double)want) > 2.0)
        fail_msg("b at (%g, %g): %g of %zu samples seen, the pinhole model says %zu", d, e, got * (double)n, n, want);
}

static void test_ground_only(void **state)
{
    (void)state;
    syn_world_t *w = hand_world(0);
    size_t n = 0;
    /* itself: every sample below the horizon is ground and seen; the sky above it never counts */
    assert_true(overlap(w, 0, 0, 0, 0, 0, 0, &n) == 1.0);
    assert_int_equal(n, (size_t)W * H / 2);
    /* facing away, and turned by the whole field of view (40°): nothing in common */
    assert_true(overlap(w, 0, 0, 0, 0, 0, 180, NULL) == 0.0);
    assert_true(overlap(w, 0, 0, 0, 0, 0, 40.5, NULL) == 0.0);
    assert_true(overlap(w, 0, 0, 0, 0, 0, -40.5, NULL) == 0.0);
    /* stepping forward or aside: the count matches the pinhole model's, sample for sample */
    const double steps[] = {0.5, 2.0, 5.0, 12.0, 40.0};
    double prev = 1.0;
    for (size_t k = 0; k < sizeof steps / sizeof steps[0]; k++) {
        check_pinhole(w, steps[k], 0, 0);
        double got = overlap(w, 0, 0, 0, steps[k], 0, 0, NULL);
        assert_true(got < prev && got > 0);
        prev = got;
    }
    check_pinhole(w, 0, 1.0, 0);
    check_pinhole(w, 3.0, -2.0, 0);
    /* stepping back: b sees everything a saw (a's view is inside b's, nothing in between) */
    assert_true(overlap(w, 0, 0, 0, -3.0, 0, 0, NULL) == 1.0);
    hand_free(w);
}

static void test_wall_occludes(void **state)
{
    (void)state;
    /* a at x = 0 looking east (+x), b at x = 20 looking west: on open ground b sees part of a's ground ... */
    syn_world_t *open = hand_world(0);
    double o_open = overlap(open, 0, 0, 0, 20, 0, 180, NULL);
    assert_true(o_open > 0.05 && o_open < 1.0);
    hand_free(open);
    /* ... with the wall at x = 10 between them, a sees the ground before it and its west face, b only its east
     * face and the ground behind: nothing in common, although a's points lie inside b's image */
    syn_world_t *w = hand_world(1);
    size_t n = 0;
    assert_true(overlap(w, 0, 0, 0, 20, 0, 180, &n) == 0.0);
    assert_int_equal(n, (size_t)W * H); /* the 30 m wall fills the sky of a's view */
    /* the same face from other places on the same side: the wall and the ground both count, as the pinhole
     * model says */
    check_pinhole(w, 0, 1.0, 1);
    check_pinhole(w, 4.0, -1.5, 1);
    double same_side = overlap(w, 0, 0, 0, 0, 1.0, 0, NULL);
    assert_true(same_side > 0.5 && same_side < 1.0);
    /* behind the wall's far side nothing of a's view is visible even when b looks toward a */
    assert_true(overlap(w, 0, 0, 0, 30, 0, 180, NULL) == 0.0);
    hand_free(w);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ground_only),
        cmocka_unit_test(test_wall_occludes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
