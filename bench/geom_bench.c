/* geom_bench — morphological opening (erode then dilate by the bit radius) of fixed
 * profiles by the exact geom2 kernel and by GEOS buffer(buffer(P, -r), r) at 8 and 32
 * quadrant segments, in the same run: CPU time per call, the ratio GEOS/migumi and the
 * area error of each against the exact area.
 *
 *   usage: geom_bench [--quick] [--profile joint|star|comb|rounded] [--reps N]
 *          geom_bench --scaling [--max N]      (families at 1k, 10k, 100k vertices)
 *          geom_bench --one FAMILY N [--geos]  (one opening, for /usr/bin/time -v)
 *          geom_bench --hash                   (bit-exact fingerprints of the results of
 *                                               open / erode / dilate / close on every
 *                                               profile and family at 1k and 10k: a
 *                                               speed change must not move them)
 *
 * Profiles (millimetres, r = 3.175 mm, a 1/4" bit):
 *   joint    a dovetail pocket with a neck and an entry channel (12 segments); exact
 *            area of the opening known in closed form (corner roundings)
 *   star     a 200-vertex random star polygon, 70% of its edges arcs
 *   comb     a 2 002-segment comb, half of its 500 teeth thinner than 2r (they vanish
 *            but for a circular cap at the root); exact area in closed form
 *   rounded  dilate(160-vertex star, 4 mm): ~80 arcs; open by r <= 4 leaves it unchanged,
 *            so the exact area is its own
 * GEOS gets the arcs flattened to chords of at most 1/256 turn. */
#include "migumi/geom2.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#ifdef MG_HAVE_GEOS
#include <geos_c.h>
#endif

#define BIT_R 3.175

static uint64_t rng_state = 0x6d6967756d69ULL;
static double urand(double lo, double hi)
{
    uint64_t z = mg_mix64(rng_state += 0x9e3779b97f4a7c15ULL);
    return lo + (hi - lo) * ((double)(z >> 11) * (1.0 / 9007199254740992.0));
}

/* Process CPU time: the benchmark machine is shared, wall time is noise (both kernels
 * run on one thread). */
static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int add_loop(mg_shape *s, const mg_vertex *v, size_t n)
{
    mg_loop l = {(mg_vertex *)v, n};
    return mg_shape_add_loop(s, &l, NULL) == MG_OK ? 0 : -1;
}

/* Exact area removed by rounding a convex corner of interior angle a with radius r. */
static double corner_loss(double a, double r)
{
    return r * r * (1.0 / tan(a / 2.0) - (MG_PI - a) / 2.0);
}

static double joint_profile(mg_shape *s)
{
    /* dovetail 28 wide at the bottom, 20 at the top, 20 deep; neck 12 wide, 10 long;
     * entry channel 60 x 10. CCW. */
    static const mg_vertex v[] = {{-14, 0, 0}, {14, 0, 0},  {10, 20, 0},  {6, 20, 0},
                                  {6, 30, 0},  {30, 30, 0}, {30, 40, 0},  {-30, 40, 0},
                                  {-30, 30, 0}, {-6, 30, 0}, {-6, 20, 0}, {-10, 20, 0}};
    add_loop(s, v, sizeof v / sizeof v[0]);
    double area = 0.5 * (28 + 20) * 20 + 12 * 10 + 60 * 10;
    double a_bottom = atan2(20.0, 4.0), a_top = MG_PI - a_bottom;
    return area - 4 * corner_loss(MG_PI / 2, BIT_R) - 2 * corner_loss(a_bottom, BIT_R) -
           2 * corner_loss(a_top, BIT_R);
}

static double vertex_angle(mg_vertex p, double qx, double qy, mg_vertex r)
{
    double ax = qx - p.x, ay = qy - p.y, bx = r.x - p.x, by = r.y - p.y;
    return fabs(atan2(ax * by - ay * bx, ax * bx + ay * by));
}

/* Turn a fraction of the edges of a star-shaped polygon around the origin into arcs,
 * each staying in its own triangle (inward) or wedge (outward) so the loop stays
 * simple. */
static void add_arcs(mg_vertex *v, size_t n, double arc_prob)
{
    for (size_t i = 0; i < n && arc_prob > 0; i++) {
        size_t j = (i + 1) % n;
        if (urand(0, 1) >= arc_prob)
            continue;
        double bi = vertex_angle(v[i], 0, 0, v[j]), bj = vertex_angle(v[j], 0, 0, v[i]);
        bool inward = urand(0, 1) < 0.5;
        double lim = inward ? fmin(bi, bj) : fmin(MG_PI - bi, MG_PI - bj);
        lim = fmin(lim, 0.9 * MG_PI / 2);
        double b = tan(urand(0.1, 0.9) * lim / 2);
        v[i].bulge = inward ? -b : b;
    }
}

/* Star polygon around the origin, arcs on a fraction of its edges. */
static void star(mg_vertex *v, size_t n, double R, double rmin, double arc_prob)
{
    double a0 = urand(0, 2 * MG_PI);
    for (size_t i = 0; i < n; i++) {
        double th = a0 + 2 * MG_PI * ((double)i + urand(-0.3, 0.3)) / (double)n;
        double rho = R * urand(rmin, 1.0);
        v[i].x = rho * cos(th);
        v[i].y = rho * sin(th);
        v[i].bulge = 0.0;
    }
    add_arcs(v, n, arc_prob);
}

static double star_profile(mg_shape *s)
{
    mg_vertex v[200];
    star(v, 200, 60.0, 0.55, 0.7);
    add_loop(s, v, 200);
    return NAN; /* no closed form: the kernel's result is the reference */
}

/* A comb of `teeth` teeth on a base 10 mm high, alternately wider and thinner than 2r
 * (the rightmost wide), gaps 0.5-6 mm: tooth widths, heights and cells (tooth + gap on
 * its left) in tw, th, cell; the loop's 2 + 4 teeth vertices in v. Returns the width. */
static double comb_build(size_t teeth, double *cell, double *tw, double *th, mg_vertex *v)
{
    const double base = 10.0, d = 2 * BIT_R;
    double total = 0.0;
    for (size_t t = 0; t < teeth; t++) {
        bool wide = (t % 2 == 0) || t + 1 == teeth;
        tw[t] = wide ? d * urand(1.1, 3.0) : d * urand(0.2, 0.9);
        cell[t] = tw[t] + urand(0.5, 6.0); /* gap on the tooth's left */
        th[t] = urand(d + 1.0, 30.0);
        total += cell[t];
    }
    size_t k = 0;
    v[k++] = (mg_vertex){0, 0, 0};
    v[k++] = (mg_vertex){total, 0, 0};
    double xr = total;
    for (size_t t = teeth; t-- > 0;) {
        double xl = xr - cell[t], xt = xr - tw[t];
        v[k++] = (mg_vertex){xr, base + th[t], 0};
        v[k++] = (mg_vertex){xt, base + th[t], 0};
        v[k++] = (mg_vertex){xt, base, 0};
        v[k++] = (mg_vertex){xl, base, 0};
        xr = xl;
    }
    return total;
}

static double comb_profile(mg_shape *s)
{
    const size_t teeth = 500;
    const double base = 10.0, d = 2 * BIT_R;
    mg_vertex *v = malloc((2 + 4 * teeth) * sizeof *v);
    double *cell = malloc(teeth * sizeof *cell), *tw = malloc(teeth * sizeof *tw), *th = malloc(teeth * sizeof *th);
    double total = comb_build(teeth, cell, tw, th, v);
    double exact = 0.0;
    for (size_t t = 0; t < teeth; t++) {
        if (tw[t] > d) {
            exact += tw[t] * th[t] - 2 * corner_loss(MG_PI / 2, BIT_R);
        } else {
            /* A thin tooth vanishes except for the cap that discs of radius r in the base
             * can poke into it: the circular segment of radius r on the chord tw. */
            double c = tw[t], h = sqrt(BIT_R * BIT_R - c * c / 4);
            exact += BIT_R * BIT_R * acos(h / BIT_R) - h * c / 2;
        }
    }
    add_loop(s, v, 2 + 4 * teeth);
    /* base with its three convex corners (bottom two, top-left), plus the wide teeth */
    exact += total * base - 3 * corner_loss(MG_PI / 2, BIT_R);
    free(v);
    free(cell);
    free(tw);
    free(th);
    return exact;
}

static double rounded_profile(mg_shape *s)
{
    mg_vertex v[160];
    star(v, 160, 50.0, 0.7, 0.0);
    mg_shape p = {NULL, 0};
    add_loop(&p, v, 160);
    mg_error err;
    if (mg_shape_dilate(&p, 4.0, s, &err) != MG_OK) {
        fprintf(stderr, "geom_bench: dilate failed: %s\n", err.msg);
        mg_shape_free(&p);
        return NAN;
    }
    mg_shape_free(&p);
    return mg_shape_area(s);
}

static size_t seg_count(const mg_shape *s, size_t *arcs)
{
    size_t n = 0;
    *arcs = 0;
    for (size_t i = 0; i < s->n; i++) {
        n += s->loops[i].n;
        for (size_t k = 0; k < s->loops[i].n; k++)
            *arcs += s->loops[i].v[k].bulge != 0.0;
    }
    return n;
}

#ifdef MG_HAVE_GEOS
static GEOSContextHandle_t ctx;

static GEOSGeometry *geos_loop(const mg_loop *l)
{
    size_t cap = 256, n = 0;
    double *xy = malloc(cap * 2 * sizeof *xy);
    for (size_t i = 0; i < l->n; i++) {
        mg_vertex a = l->v[i], b = l->v[(i + 1) % l->n];
        mg_arc arc;
        size_t m = mg_seg_arc(a, b, &arc) ? (size_t)ceil(fabs(arc.sweep) / (2 * MG_PI / 256)) : 1;
        for (size_t k = 0; k < m; k++) {
            if (n + 2 >= cap) {
                cap *= 2;
                xy = realloc(xy, cap * 2 * sizeof *xy);
            }
            double ang = m > 1 ? arc.a0 + arc.sweep * (double)k / (double)m : 0.0;
            xy[2 * n] = k == 0 ? a.x : arc.c.x + arc.r * cos(ang);
            xy[2 * n + 1] = k == 0 ? a.y : arc.c.y + arc.r * sin(ang);
            n++;
        }
    }
    xy[2 * n] = xy[0];
    xy[2 * n + 1] = xy[1];
    n++;
    GEOSCoordSequence *cs = GEOSCoordSeq_create_r(ctx, (unsigned)n, 2);
    for (size_t i = 0; i < n; i++)
        GEOSCoordSeq_setXY_r(ctx, cs, (unsigned)i, xy[2 * i], xy[2 * i + 1]);
    free(xy);
    return GEOSGeom_createPolygon_r(ctx, GEOSGeom_createLinearRing_r(ctx, cs), NULL, 0);
}

static GEOSGeometry *geos_shape(const mg_shape *s)
{
    GEOSGeometry *acc = NULL;
    for (size_t i = 0; i < s->n; i++) {
        GEOSGeometry *p = geos_loop(&s->loops[i]);
        if (!acc) {
            acc = p;
            continue;
        }
        GEOSGeometry *x = GEOSSymDifference_r(ctx, acc, p);
        GEOSGeom_destroy_r(ctx, acc);
        GEOSGeom_destroy_r(ctx, p);
        acc = x;
    }
    return acc;
}

static size_t geos_points(const GEOSGeometry *g)
{
    int n = GEOSGetNumCoordinates_r(ctx, g);
    return n > 0 ? (size_t)n : 0;
}
#endif

/* ---- scaling families at constant feature size: the shape grows with n ---- */

/* A ring of n vertices about 1.6 mm apart with radial jitter of +-amp mm; arcs on a
 * fraction of the edges. */
static void ring(mg_shape *s, size_t n, double amp, double arc_prob)
{
    mg_vertex *v = malloc(n * sizeof *v);
    double R = 1.6 * (double)n / (2 * MG_PI) + 2 * amp;
    for (size_t i = 0; i < n; i++) {
        double th = 2 * MG_PI * ((double)i + urand(-0.3, 0.3)) / (double)n;
        double rho = R + urand(-amp, amp);
        v[i] = (mg_vertex){rho * cos(th), rho * sin(th), 0.0};
    }
    add_arcs(v, n, arc_prob);
    add_loop(s, v, n);
    free(v);
}

/* A comb of about n / 4 teeth (comb_build). */
static void comb_n(mg_shape *s, size_t n)
{
    size_t teeth = n / 4 > 1 ? n / 4 : 1;
    mg_vertex *v = malloc((2 + 4 * teeth) * sizeof *v);
    double *cell = malloc(teeth * sizeof *cell), *tw = malloc(teeth * sizeof *tw), *th = malloc(teeth * sizeof *th);
    comb_build(teeth, cell, tw, th, v);
    add_loop(s, v, 2 + 4 * teeth);
    free(v);
    free(cell);
    free(tw);
    free(th);
}

static void make_family(const char *fam, size_t n, mg_shape *s)
{
    rng_state = 0x6d6967756d69ULL ^ (uint64_t)n; /* the same shape for (family, n) in every mode */
    if (!strcmp(fam, "star"))
        ring(s, n, 4.0, 0.0);
    else if (!strcmp(fam, "polyarc"))
        ring(s, n, 4.0, 0.7);
    else
        comb_n(s, n);
}

/* --reps N: exactly N calls each (for instruction counting under callgrind). */
static size_t fixed_reps;
static bool more(size_t reps, double el, double min_time);

typedef struct timing {
    double per_call; /* seconds */
    double area;
} timing;

static timing time_migumi(const mg_shape *s, double min_time)
{
    timing t = {NAN, NAN};
    size_t reps = 0;
    double t0 = now(), el = 0.0;
    do {
        mg_shape out = {NULL, 0};
        mg_error err;
        if (mg_shape_open(s, BIT_R, &out, &err) != MG_OK) {
            fprintf(stderr, "geom_bench: mg_shape_open failed: %s\n", err.msg);
            return t;
        }
        if (reps == 0)
            t.area = mg_shape_area(&out);
        mg_shape_free(&out);
        reps++;
        el = now() - t0;
    } while (more(reps, el, min_time));
    t.per_call = el / (double)reps;
    return t;
}

#ifdef MG_HAVE_GEOS
static timing time_geos(const GEOSGeometry *g, int quadsegs, double min_time)
{
    timing t = {NAN, NAN};
    size_t reps = 0;
    double t0 = now(), el = 0.0;
    do {
        GEOSGeometry *e = GEOSBuffer_r(ctx, g, -BIT_R, quadsegs);
        GEOSGeometry *o = e ? GEOSBuffer_r(ctx, e, BIT_R, quadsegs) : NULL;
        if (!o) {
            fprintf(stderr, "geom_bench: GEOSBuffer failed\n");
            if (e)
                GEOSGeom_destroy_r(ctx, e);
            return t;
        }
        if (reps == 0)
            GEOSArea_r(ctx, o, &t.area);
        GEOSGeom_destroy_r(ctx, e);
        GEOSGeom_destroy_r(ctx, o);
        reps++;
        el = now() - t0;
    } while (more(reps, el, min_time));
    t.per_call = el / (double)reps;
    return t;
}

/* Separate functions so that a profiler attributes the two settings apart. */
__attribute__((noinline)) static timing time_geos_q8(const GEOSGeometry *g, double min_time)
{
    return time_geos(g, 8, min_time);
}

__attribute__((noinline)) static timing time_geos_q32(const GEOSGeometry *g, double min_time)
{
    return time_geos(g, 32, min_time);
}
#endif

static bool more(size_t reps, double el, double min_time)
{
    if (fixed_reps)
        return reps < fixed_reps;
    return (el < min_time || reps < 3) && reps < 100000;
}

static void fmt_time(char *buf, size_t cap, double s)
{
    if (!(s == s))
        snprintf(buf, cap, "-");
    else if (s < 1e-3)
        snprintf(buf, cap, "%.1f us", s * 1e6);
    else
        snprintf(buf, cap, "%.2f ms", s * 1e3);
}

static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* CPU seconds of one opening of s by migumi (and GEOS q=32 if g); NAN on failure. */
static double cpu_migumi(const mg_shape *s, double *area)
{
    mg_shape out = {NULL, 0};
    mg_error err;
    double t0 = cpu_now();
    if (mg_shape_open(s, BIT_R, &out, &err) != MG_OK) {
        fprintf(stderr, "geom_bench: mg_shape_open failed: %s\n", err.msg);
        return NAN;
    }
    double t = cpu_now() - t0;
    *area = mg_shape_area(&out);
    mg_shape_free(&out);
    return t;
}

#ifdef MG_HAVE_GEOS
static double cpu_geos(const mg_shape *s, double *area)
{
    GEOSGeometry *g = geos_shape(s);
    double t0 = cpu_now();
    GEOSGeometry *e = GEOSBuffer_r(ctx, g, -BIT_R, 32);
    GEOSGeometry *o = e ? GEOSBuffer_r(ctx, e, BIT_R, 32) : NULL;
    double t = cpu_now() - t0;
    *area = NAN;
    if (o)
        GEOSArea_r(ctx, o, area);
    if (e)
        GEOSGeom_destroy_r(ctx, e);
    if (o)
        GEOSGeom_destroy_r(ctx, o);
    GEOSGeom_destroy_r(ctx, g);
    return o ? t : NAN;
}
#endif

/* Least-squares slope of log t against log n. */
static double fit_exponent(const double *n, const double *t, size_t k)
{
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (size_t i = 0; i < k; i++) {
        double x = log(n[i]), y = log(t[i]);
        sx += x, sy += y, sxx += x * x, sxy += x * y;
    }
    return ((double)k * sxy - sx * sy) / ((double)k * sxx - sx * sx);
}

static int run_scaling(size_t nmax)
{
    const char *fams[] = {"star", "polyarc", "comb"};
    const size_t sizes[] = {1000, 10000, 100000};
    printf("geom_bench --scaling: opening by r = %.3f mm, CPU seconds per call; exponent = slope of\n"
           "log t over log n (all sizes; and from 10k to 100k)\n",
           BIT_R);
    printf("%-8s %8s | %10s %14s | %10s %14s | %s\n", "family", "n", "migumi", "area", "GEOS q=32", "area",
           "ratio");
    int rc = 0;
    for (size_t f = 0; f < 3; f++) {
        double ns[3], tm[3], tg[3];
        size_t k = 0;
        for (size_t i = 0; i < 3 && sizes[i] <= nmax; i++, k++) {
            mg_shape s = {NULL, 0};
            make_family(fams[f], sizes[i], &s);
            size_t arcs;
            ns[i] = (double)seg_count(&s, &arcs);
            double am = NAN, ag = NAN;
            tm[i] = cpu_migumi(&s, &am);
            tg[i] = NAN;
#ifdef MG_HAVE_GEOS
            tg[i] = cpu_geos(&s, &ag);
#endif
            if (tm[i] != tm[i])
                rc = 1;
            printf("%-8s %8.0f | %10.4f %14.6f | %10.4f %14.6f | %.1fx\n", fams[f], ns[i], tm[i], am, tg[i], ag,
                   tg[i] / tm[i]);
            fflush(stdout);
            mg_shape_free(&s);
        }
        if (k >= 2) {
            printf("%-8s exponent migumi %.2f (10k-100k %.2f), GEOS q=32 %.2f (10k-100k %.2f)\n", fams[f],
                   fit_exponent(ns, tm, k), k == 3 ? fit_exponent(ns + 1, tm + 1, 2) : NAN, fit_exponent(ns, tg, k),
                   k == 3 ? fit_exponent(ns + 1, tg + 1, 2) : NAN);
        }
    }
    return rc;
}

static int run_one(const char *fam, size_t n, bool geos)
{
    mg_shape s = {NULL, 0};
    make_family(fam, n, &s);
    double a = NAN, t;
#ifdef MG_HAVE_GEOS
    t = geos ? cpu_geos(&s, &a) : cpu_migumi(&s, &a);
#else
    (void)geos;
    t = cpu_migumi(&s, &a);
#endif
    size_t arcs;
    printf("%s %s n=%zu: %.4f s CPU, area %.6f\n", geos ? "GEOS q=32" : "migumi", fam, seg_count(&s, &arcs), t, a);
    mg_shape_free(&s);
    return t == t ? 0 : 1;
}

/* FNV-1a over the bytes of every vertex of s (loop count and sizes included). */
static uint64_t shape_hash(const mg_shape *s)
{
    uint64_t h = 0xcbf29ce484222325ULL;
    size_t sizes[2] = {s->n, 0};
    for (size_t i = 0; i <= s->n; i++) {
        if (i > 0) {
            sizes[1] = s->loops[i - 1].n;
            const unsigned char *p = (const unsigned char *)s->loops[i - 1].v;
            for (size_t k = 0; k < sizes[1] * sizeof(mg_vertex); k++)
                h = (h ^ p[k]) * 0x100000001b3ULL;
        }
        const unsigned char *q = (const unsigned char *)sizes;
        for (size_t k = 0; k < sizeof sizes; k++)
            h = (h ^ q[k]) * 0x100000001b3ULL;
    }
    return h;
}

static int run_hash(void)
{
    static double (*const makers[])(mg_shape *) = {joint_profile, star_profile, comb_profile, rounded_profile};
    static const char *const names[] = {"joint", "star", "comb", "rounded"};
    static const char *const fams[] = {"star", "polyarc", "comb"};
    static const size_t sizes[] = {1000, 10000};
    static mg_status (*const ops[])(const mg_shape *, double, mg_shape *, mg_error *) = {
        mg_shape_open, mg_shape_erode, mg_shape_dilate, mg_shape_close};
    int rc = 0;
    for (size_t k = 0; k < 4 + 3 * 2; k++) {
        mg_shape s = {NULL, 0};
        char name[32];
        if (k < 4) {
            rng_state = 0x6d6967756d69ULL;
            makers[k](&s);
            snprintf(name, sizeof name, "%s", names[k]);
        } else {
            make_family(fams[(k - 4) / 2], sizes[(k - 4) % 2], &s);
            snprintf(name, sizeof name, "%s-%zu", fams[(k - 4) / 2], sizes[(k - 4) % 2]);
        }
        printf("%-14s", name);
        for (int o = 0; o < 4; o++) {
            mg_shape out = {NULL, 0};
            mg_error err;
            if (ops[o](&s, BIT_R, &out, &err) != MG_OK) {
                printf(" failed");
                rc = 1;
                continue;
            }
            printf(" %016llx", (unsigned long long)shape_hash(&out));
            mg_shape_free(&out);
        }
        printf("\n");
        mg_shape_free(&s);
    }
    return rc;
}

int main(int argc, char **argv)
{
    double min_time = 0.5;
    const char *only = NULL;
    bool scaling = false, geos_one = false;
    size_t nmax = 100000;
    const char *one = NULL;
    size_t one_n = 0;
    bool malloc_default = false;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--scaling"))
            scaling = true;
        else if (!strcmp(argv[i], "--max") && i + 1 < argc)
            nmax = (size_t)strtoul(argv[++i], NULL, 10);
        else if (!strcmp(argv[i], "--one") && i + 2 < argc) {
            one = argv[++i];
            one_n = (size_t)strtoul(argv[++i], NULL, 10);
        } else if (!strcmp(argv[i], "--geos"))
            geos_one = true;
        else if (!strcmp(argv[i], "--hash"))
            return run_hash();
        else if (!strcmp(argv[i], "--malloc-default"))
            malloc_default = true;
        else if (!strcmp(argv[i], "--quick"))
            min_time = 0.05;
        else if (!strcmp(argv[i], "--profile") && i + 1 < argc)
            only = argv[++i];
        else if (!strcmp(argv[i], "--reps") && i + 1 < argc)
            fixed_reps = (size_t)strtoul(argv[++i], NULL, 10);
        else {
            fprintf(stderr, "usage: geom_bench [--quick] [--profile joint|star|comb|rounded] [--reps N] [--malloc-default]\n"
                            "       geom_bench --scaling [--max N]\n"
                            "       geom_bench --one star|polyarc|comb N [--geos]\n"
                            "       geom_bench --hash\n");
            return 2;
        }
    }
    /* as migumi's CLI does (cli/main.c, keep_freed_memory): freed scratch stays in the
     * process for the next call; --malloc-default measures glibc's defaults. GEOS runs in
     * the same process under the same setting. */
#if defined(__GLIBC__)
    if (!malloc_default) {
        mallopt(M_MMAP_THRESHOLD, 32 << 20);
        mallopt(M_TRIM_THRESHOLD, 256 << 20);
    }
#else
    (void)malloc_default;
#endif
#ifdef MG_HAVE_GEOS
    ctx = GEOS_init_r();
#endif
    if (scaling || one) {
        int r = scaling ? run_scaling(nmax) : run_one(one, one_n, geos_one);
#ifdef MG_HAVE_GEOS
        GEOS_finish_r(ctx);
#endif
        return r;
    }
#ifdef MG_HAVE_GEOS
    printf("geom_bench: opening by r = %.3f mm, migumi %s vs GEOS %s\n", BIT_R, mg_version(), GEOSversion());
#else
    printf("geom_bench: opening by r = %.3f mm, migumi %s (built without GEOS: no comparison)\n", BIT_R,
           mg_version());
#endif
    printf("%-8s %6s %5s | %10s %12s | %10s %7s %9s | %10s %7s %9s | %s\n", "profile", "segs", "arcs", "migumi",
           "err(exact)", "GEOS q=8", "ratio", "err", "GEOS q=32", "ratio", "err", "area (mm^2)");
    struct {
        const char *name;
        double (*make)(mg_shape *);
    } profiles[] = {{"joint", joint_profile}, {"star", star_profile}, {"comb", comb_profile}, {"rounded", rounded_profile}};
    int rc = 0;
    for (size_t p = 0; p < sizeof profiles / sizeof profiles[0]; p++) {
        if (only && strcmp(only, profiles[p].name) != 0)
            continue;
        mg_shape s = {NULL, 0};
        double exact = profiles[p].make(&s);
        size_t arcs, segs = seg_count(&s, &arcs);
        timing m = time_migumi(&s, min_time);
        if (m.per_call != m.per_call)
            rc = 1;
        double ref = exact == exact ? exact : m.area;
        char tm[32], t8[32] = "-", t32[32] = "-", em[32] = "(reference)", e8[32] = "-", e32[32] = "-",
                     r8[32] = "-", r32[32] = "-";
        fmt_time(tm, sizeof tm, m.per_call);
        if (exact == exact)
            snprintf(em, sizeof em, "%.1e", fabs(m.area - exact) / fabs(exact));
#ifdef MG_HAVE_GEOS
        GEOSGeometry *g = geos_shape(&s);
        timing g8 = time_geos_q8(g, min_time), g32 = time_geos_q32(g, min_time);
        fmt_time(t8, sizeof t8, g8.per_call);
        fmt_time(t32, sizeof t32, g32.per_call);
        snprintf(r8, sizeof r8, "%.1fx", g8.per_call / m.per_call);
        snprintf(r32, sizeof r32, "%.1fx", g32.per_call / m.per_call);
        snprintf(e8, sizeof e8, "%.1e", fabs(g8.area - ref) / fabs(ref));
        snprintf(e32, sizeof e32, "%.1e", fabs(g32.area - ref) / fabs(ref));
        size_t gp = geos_points(g);
        GEOSGeom_destroy_r(ctx, g);
#else
        size_t gp = 0;
        (void)ref;
#endif
        printf("%-8s %6zu %5zu | %10s %12s | %10s %7s %9s | %10s %7s %9s | %.10g", profiles[p].name, segs, arcs, tm, em,
               t8, r8, e8, t32, r32, e32, m.area);
        if (gp)
            printf(" (GEOS input %zu points)", gp);
        printf("\n");
        mg_shape_free(&s);
    }
#ifdef MG_HAVE_GEOS
    GEOS_finish_r(ctx);
#endif
    printf("ratio = GEOS time / migumi time (> 1: migumi faster); err = |area - exact| / exact, exact from the\n"
           "closed form (joint, comb, rounded) or the kernel's own result (star).\n");
    return rc;
}
