/* Sampling of shape boundaries by arc length, and derivatives of a sample point with
 * respect to its segment's parameters (for the optimiser's chain rule).
 *
 * Every segment a -> b with bulge beta is written in its chord frame:
 *     p(t) = M + X(t, psi) h + Y(t, psi) n
 * with M = (a + b)/2, h = (b - a)/2, n = h rotated by +90 degrees, psi = 2 atan(beta)
 * (half the signed sweep) and, with u = 2t - 1,
 *     X = sin(u psi) / sin(psi),   Y = (cos(psi) - cos(u psi)) / sin(psi)
 *       = u S(u psi) / S(psi)      = -2 psi t (1-t) S(t psi) S((1-t) psi) / S(psi)
 * where S(x) = sin(x)/x. t is the fraction of the sweep (uniform in angle), and for
 * beta = 0 the formulas reduce to the straight segment X = u, Y = 0, so lines and
 * arcs share one smooth parametrisation (differentiable across beta = 0). Writing
 * everything through S and S' (computed by series near 0) avoids the cancellation
 * of the naive quotient rule for small bulges. */
#include "migumi/geom2.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

/* S(x) = sin(x)/x. */
static double sinc(double x)
{
    if (fabs(x) < 1e-4) {
        double x2 = x * x;
        return 1.0 - x2 / 6.0 + x2 * x2 / 120.0;
    }
    return sin(x) / x;
}

/* S'(x) = (x cos x - sin x) / x^2, by its series for |x| < 1 (no cancellation). */
static double dsinc(double x)
{
    if (fabs(x) >= 1.0)
        return (x * cos(x) - sin(x)) / (x * x);
    /* S'(x) = sum_{k>=1} (-1)^k 2k x^(2k-1) / (2k+1)! */
    double x2 = x * x, term = x, sum = 0.0; /* term = x^(2k-1) */
    double fact = 6.0;                      /* (2k+1)! */
    double sign = -1.0;
    for (int k = 1; k <= 12; k++) {
        sum += sign * (2.0 * k) * term / fact;
        term *= x2;
        fact *= (2.0 * k + 2.0) * (2.0 * k + 3.0);
        sign = -sign;
    }
    return sum;
}

typedef struct seg_frame {
    double mx, my, hx, hy; /* chord midpoint and half chord */
    double psi;            /* half sweep, signed */
} seg_frame;

static seg_frame frame_of(mg_vertex a, mg_vertex b)
{
    seg_frame f;
    f.mx = 0.5 * (a.x + b.x);
    f.my = 0.5 * (a.y + b.y);
    f.hx = 0.5 * (b.x - a.x);
    f.hy = 0.5 * (b.y - a.y);
    f.psi = 2.0 * atan(a.bulge);
    return f;
}

/* Chord-frame coordinates of parameter t. */
static void chord_xy(double t, double psi, double *X, double *Y)
{
    double u = 2.0 * t - 1.0;
    double sp = sinc(psi);
    *X = u * sinc(u * psi) / sp;
    *Y = -2.0 * psi * t * (1.0 - t) * sinc(t * psi) * sinc((1.0 - t) * psi) / sp;
}

static mg_vec2 frame_point(const seg_frame *f, double t)
{
    double X, Y;
    chord_xy(t, f->psi, &X, &Y);
    mg_vec2 p = {f->mx + X * f->hx - Y * f->hy, f->my + X * f->hy + Y * f->hx};
    return p;
}

/* Segment length: chord / S(psi). */
static double frame_length(const seg_frame *f)
{
    return 2.0 * hypot(f->hx, f->hy) / sinc(f->psi);
}

void mg_sample_point_derivs(mg_vertex a, mg_vertex b, double t, mg_vec2 dp[5])
{
    seg_frame f = frame_of(a, b);
    double psi = f.psi, u = 2.0 * t - 1.0, m = 1.0 - t;
    double X, Y;
    chord_xy(t, psi, &X, &Y);

    /* p = M + X h + Y R h:  d/da = I/2 - (X I + Y R)/2,  d/db = I/2 + (X I + Y R)/2,
     * with R the +90 degree rotation [[0,-1],[1,0]]. */
    dp[0].x = 0.5 * (1.0 - X); /* d/dax */
    dp[0].y = -0.5 * Y;
    dp[1].x = 0.5 * Y;         /* d/day */
    dp[1].y = 0.5 * (1.0 - X);
    dp[2].x = 0.5 * (1.0 + X); /* d/dbx */
    dp[2].y = 0.5 * Y;
    dp[3].x = -0.5 * Y;        /* d/dby */
    dp[3].y = 0.5 * (1.0 + X);

    /* d/dpsi of X and Y through S and S'. */
    double Sp = sinc(psi), dSp = dsinc(psi);
    double Su = sinc(u * psi), dSu = dsinc(u * psi);
    double dX = u * (u * dSu * Sp - Su * dSp) / (Sp * Sp);
    double St = sinc(t * psi), dSt = dsinc(t * psi);
    double Sm = sinc(m * psi), dSm = dsinc(m * psi);
    double dY = -2.0 * t * m / Sp *
                (St * Sm + psi * (t * dSt * Sm + m * St * dSm - St * Sm * dSp / Sp));
    double dpsi = 2.0 / (1.0 + a.bulge * a.bulge);
    dX *= dpsi;
    dY *= dpsi;
    dp[4].x = dX * f.hx - dY * f.hy;
    dp[4].y = dX * f.hy + dY * f.hx;
}

mg_status mg_shape_sample(const mg_shape *s, double spacing, mg_sample **out, size_t *n, mg_error *err)
{
    *out = NULL;
    *n = 0;
    if (!(spacing > 0.0) || !isfinite(spacing))
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "sample spacing must be a positive finite number (got %g)",
                       spacing);
    /* Pass 1: count, validating the geometry. */
    const double max_samples = 1e8;
    double total = 0.0;
    for (size_t li = 0; li < s->n; li++) {
        const mg_loop *l = &s->loops[li];
        for (size_t i = 0; i < l->n; i++) {
            mg_vertex a = l->v[i], b = l->v[(i + 1) % l->n];
            if (!isfinite(a.x) || !isfinite(a.y) || !isfinite(a.bulge))
                return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "loop %zu vertex %zu is not finite", li, i);
            seg_frame f = frame_of(a, b);
            double len = frame_length(&f);
            if (!isfinite(len))
                return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "loop %zu segment %zu has no finite length", li, i);
            total += ceil(len / spacing);
            if (total > max_samples)
                return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0,
                               "sample spacing %g is too small for this shape (more than %.0f samples)", spacing,
                               max_samples);
        }
    }
    size_t count = (size_t)total;
    if (count == 0)
        return MG_OK;
    mg_sample *smp = malloc(count * sizeof *smp);
    if (!smp)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    size_t k = 0;
    for (size_t li = 0; li < s->n; li++) {
        const mg_loop *l = &s->loops[li];
        for (size_t i = 0; i < l->n; i++) {
            mg_vertex a = l->v[i], b = l->v[(i + 1) % l->n];
            seg_frame f = frame_of(a, b);
            double len = frame_length(&f);
            size_t m = (size_t)ceil(len / spacing);
            double hl = hypot(f.hx, f.hy);
            for (size_t j = 0; j < m && k < count; j++) {
                double t = ((double)j + 0.5) / (double)m;
                mg_sample *q = &smp[k++];
                q->p = frame_point(&f, t);
                /* Tangent = unit half chord rotated by u psi; the interior is on the left
                 * (outer loops CCW, holes CW), so the outward normal is its right side. */
                double ang = (2.0 * t - 1.0) * f.psi;
                double c = cos(ang), sn = sin(ang);
                double tx = (c * f.hx - sn * f.hy) / hl, ty = (sn * f.hx + c * f.hy) / hl;
                q->normal.x = ty;
                q->normal.y = -tx;
                q->loop = li;
                q->seg = i;
                q->t = t;
                q->ds = len / (double)m;
            }
        }
    }
    *out = smp;
    *n = k;
    return MG_OK;
}
