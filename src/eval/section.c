/* Exact 2D cross-sections of evaluated parts in arbitrary planes. */
#include "migumi/eval.h"
#include "migumi/vec.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* A cut normal within this (cosine) of the section plane counts as parallel to it, or of
 * the plane normal as perpendicular: the section is then exact without an affine map. */
#define EV_SECTION_PARALLEL_TOL 1e-12

/* *acc = *acc - b. */
static mg_status shape_subtract(mg_shape *acc, const mg_shape *b, mg_error *err)
{
    mg_shape r;
    mg_status st = mg_shape_boolean(acc, b, MG_BOOL_DIFFERENCE, &r, err);
    if (st) {
        mg_shape_free(&r);
        return st;
    }
    mg_shape_free(acc);
    *acc = r;
    return MG_OK;
}

/* ---------------------------------------------------------------- sections */

typedef struct bound2 { double x0, y0, x1, y1; } bound2;

/* Sutherland-Hodgman: keep a x + b y + c >= 0 */
static size_t clip_halfplane(const mg_vec2 *in, size_t n, double a, double b, double c, mg_vec2 *out)
{
    size_t m = 0;
    for (size_t i = 0; i < n; i++) {
        mg_vec2 p = in[i], q = in[(i + 1) % n];
        double fp = a * p.x + b * p.y + c, fq = a * q.x + b * q.y + c;
        if (fp >= 0)
            out[m++] = p;
        if ((fp >= 0) != (fq >= 0)) {
            double s = fp / (fp - fq);
            out[m++] = (mg_vec2){p.x + s * (q.x - p.x), p.y + s * (q.y - p.y)};
        }
    }
    return m;
}

static mg_status prism_section(const mg_prism *pr, const mg_frame *P, const bound2 *bd, double tol,
                               mg_shape *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    if (pr->shape.n == 0)
        return MG_OK;
    const mg_frame *f = &pr->frame;
    mg_vec3 od = mg_v3_sub(P->origin, f->origin);
    double A[2][2] = {{mg_v3_dot(P->u, f->u), mg_v3_dot(P->v, f->u)}, {mg_v3_dot(P->u, f->v), mg_v3_dot(P->v, f->v)}};
    double b[2] = {mg_v3_dot(od, f->u), mg_v3_dot(od, f->v)};
    double c1 = mg_v3_dot(P->u, f->n), c2 = mg_v3_dot(P->v, f->n), c0 = mg_v3_dot(od, f->n);
    double cn = sqrt(c1 * c1 + c2 * c2);
    double det = A[0][0] * A[1][1] - A[0][1] * A[1][0];
    mg_status st;
    if (cn <= EV_SECTION_PARALLEL_TOL) {
        if (c0 < pr->zlo || c0 > pr->zhi)
            return MG_OK;
        /* orthogonal A: inverse = transpose */
        double Ai[2][2] = {{A[0][0], A[1][0]}, {A[0][1], A[1][1]}};
        mg_vec2 t = {-(Ai[0][0] * b[0] + Ai[0][1] * b[1]), -(Ai[1][0] * b[0] + Ai[1][1] * b[1])};
        return mg_shape_affine(&pr->shape, Ai, t, tol, out, err);
    }
    double ex = c1 / cn, ey = c2 / cn;
    /* extent of the bound along e and e_perp */
    double cx[4] = {bd->x0, bd->x1, bd->x1, bd->x0}, cy[4] = {bd->y0, bd->y0, bd->y1, bd->y1};
    double tb = 0, sb = 0;
    for (int k = 0; k < 4; k++) {
        tb = fmax(tb, fabs(cx[k] * ex + cy[k] * ey));
        sb = fmax(sb, fabs(-cx[k] * ey + cy[k] * ex));
    }
    tb += 1;
    sb += 1;
    if (fabs(det) <= EV_SECTION_PARALLEL_TOL) {
        /* the cut normal lies in the plane: rectangles */
        double pxv = -ey, pyv = ex; /* e_perp */
        mg_vec2 D = {A[0][0] * pxv + A[0][1] * pyv, A[1][0] * pxv + A[1][1] * pyv};
        mg_ivals iv = {0};
        st = mg_shape_line(&pr->shape, (mg_vec2){b[0], b[1]}, D, &iv, err);
        if (st) {
            mg_ivals_free(&iv);
            return st;
        }
        double t0 = (pr->zlo - c0) / cn, t1 = (pr->zhi - c0) / cn;
        if (t0 < -tb)
            t0 = -tb;
        if (t1 > tb)
            t1 = tb;
        for (size_t i = 0; i < iv.n && !st && t1 > t0; i++) {
            double s0 = fmax(iv.t[2 * i], -sb), s1 = fmin(iv.t[2 * i + 1], sb);
            if (!(s1 > s0))
                continue;
            mg_vec2 q[4] = {{s0 * pxv + t0 * ex, s0 * pyv + t0 * ey},
                            {s1 * pxv + t0 * ex, s1 * pyv + t0 * ey},
                            {s1 * pxv + t1 * ex, s1 * pyv + t1 * ey},
                            {s0 * pxv + t1 * ex, s0 * pyv + t1 * ey}};
            mg_shape r;
            st = mg_shape_polygon(q, 4, &r, err);
            for (size_t l = 0; l < r.n && !st; l++)
                st = mg_shape_add_loop(out, &r.loops[l], err);
            mg_shape_free(&r);
        }
        mg_ivals_free(&iv);
        if (st)
            mg_shape_free(out);
        return st;
    }
    /* oblique: affine pre-image of the profile, clipped to zlo <= Z <= zhi */
    double Ai[2][2] = {{A[1][1] / det, -A[0][1] / det}, {-A[1][0] / det, A[0][0] / det}};
    mg_vec2 t = {-(Ai[0][0] * b[0] + Ai[0][1] * b[1]), -(Ai[1][0] * b[0] + Ai[1][1] * b[1])};
    mg_shape pre;
    st = mg_shape_affine(&pr->shape, Ai, t, tol, &pre, err);
    if (st)
        return st;
    mg_vec2 poly[16], tmp[16];
    size_t n = 4;
    poly[0] = (mg_vec2){bd->x0, bd->y0};
    poly[1] = (mg_vec2){bd->x1, bd->y0};
    poly[2] = (mg_vec2){bd->x1, bd->y1};
    poly[3] = (mg_vec2){bd->x0, bd->y1};
    n = clip_halfplane(poly, n, c1, c2, c0 - pr->zlo, tmp); /* Z - zlo >= 0 */
    memcpy(poly, tmp, n * sizeof *poly);
    if (isfinite(pr->zhi)) {
        n = clip_halfplane(poly, n, -c1, -c2, pr->zhi - c0, tmp);
        memcpy(poly, tmp, n * sizeof *poly);
    }
    mg_shape strip;
    st = mg_shape_polygon(poly, n, &strip, err);
    if (!st)
        st = mg_shape_boolean(&pre, &strip, MG_BOOL_INTERSECTION, out, err);
    mg_shape_free(&pre);
    mg_shape_free(&strip);
    return st;
}

static bound2 plane_bound(const mg_eval_part *p, const mg_frame *P)
{
    bound2 b = {INFINITY, INFINITY, -INFINITY, -INFINITY};
    for (int k = 0; k < 8; k++) {
        mg_vec3 c = {(k & 1) ? p->hi.x : p->lo.x, (k & 2) ? p->hi.y : p->lo.y, (k & 4) ? p->hi.z : p->lo.z};
        mg_vec3 d = mg_v3_sub(c, P->origin);
        double x = mg_v3_dot(d, P->u), y = mg_v3_dot(d, P->v);
        b.x0 = fmin(b.x0, x);
        b.x1 = fmax(b.x1, x);
        b.y0 = fmin(b.y0, y);
        b.y1 = fmax(b.y1, y);
    }
    double m = 1 + 0.01 * fmax(b.x1 - b.x0, b.y1 - b.y0);
    b.x0 -= m;
    b.y0 -= m;
    b.x1 += m;
    b.y1 += m;
    return b;
}

mg_status mg_eval_part_section_direct(const mg_eval_part *p, const mg_frame *plane, double flatten_tol,
                                      mg_shape *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    if (!(flatten_tol > 0))
        flatten_tol = MG_EVAL_FLATTEN_TOL;
    mg_frame P = mg_frame_xform(&p->inv, plane); /* into the part's frame */
    bound2 bd = plane_bound(p, &P);
    mg_status st = prism_section(&p->stock, &P, &bd, flatten_tol, out, err);
    for (size_t c = 0; c < p->ncuts && !st && out->n > 0; c++) {
        mg_shape cs;
        st = prism_section(&p->cuts[c], &P, &bd, flatten_tol, &cs, err);
        if (!st && cs.n > 0)
            st = shape_subtract(out, &cs, err);
        mg_shape_free(&cs);
    }
    if (st)
        mg_shape_free(out);
    return st;
}

