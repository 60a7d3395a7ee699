/* Parallel offset with round joins and exact arcs, and the morphology built on it.
 *
 * 1. Raw offset: every segment moves d to its right (outward for a normalised shape:
 *    outer loops CCW, holes CW); arcs keep their centre and change radius (a radius
 *    that reaches zero becomes the chord between the two reflected end points, which
 *    is always closer than |d| to the arc and gets filtered); consecutive offsets are
 *    always joined by an arc of radius |d| around the original vertex.
 * 2. All raw loops of the shape go into one arrangement: split at every crossing.
 * 3. Filter: a piece survives if its midpoint's signed distance to the original
 *    shape is d (within tolerance): sdf >= d - eps for d > 0, sdf <= d + eps for d < 0.
 * 4. Coincident surviving pieces cancel by direction; stitch. */
#include "geom2/kernel.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* The original shape's segments, indexed by bands (pg) or, where the bands are
 * crowded, by a tree: the two give the same answers. */
typedef struct off_user {
    const gseg *segs;
    const pgrid *pg; /* NULL: use tree */
    const bvh *tree;
    double d, eps;
    size_t wit; /* the original segment that dropped the last piece (SIZE_MAX: none) */
} off_user;

/* Band entries per original segment: the filter's queries are near the curve, few
 * per segment; a smaller index is cheaper to build and to page in. */
#define OFF_BAND_ENTRIES 4

static int off_classify(const arr_ctx *A, const gseg *rep, const size_t *members, const int *dir,
                        size_t nmem, void *user)
{
    (void)A;
    (void)members;
    off_user *u = user;
    mg_vec2 m = mg_seg_point(rep, 0.5);
    /* valid iff no original segment is closer than |d| - eps and m is on the offset
     * side (outside for d > 0, inside for d < 0). Pieces come in order along the raw
     * curves: the segment that dropped the last one often drops this one too, and
     * testing it first gives the full query's answer (gseg_within). */
    double rr = fabs(u->d) - u->eps;
    if (u->wit != SIZE_MAX && gseg_within(&u->segs[u->wit], m, rr))
        return 0;
    if (u->pg ? pgrid_any_within(u->pg, m, rr, &u->wit) : bvh_within_witness(u->tree, m, rr, -1, &u->wit))
        return 0;
    bool inside = (u->pg ? pgrid_parity(u->pg, m, -1) : bvh_parity(u->tree, m, -1, -1)) != 0;
    if (inside != (u->d < 0))
        return 0;
    int net = 0;
    for (size_t k = 0; k < nmem; k++)
        net += dir[k];
    return net > 0 ? 1 : (net < 0 ? -1 : 0);
}

static mg_status push(gseg **out, size_t *n, size_t *cap, mg_vec2 a, mg_vec2 b, double bulge,
                      mg_error *err)
{
    if (a.x == b.x && a.y == b.y)
        return MG_OK;
    if (*n == *cap) {
        size_t nc = *cap ? 2 * *cap : 64;
        gseg *p = realloc(*out, nc * sizeof *p);
        if (!p)
            return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        *out = p;
        *cap = nc;
    }
    mg_seg_make(&(*out)[*n], a, b, bulge);
    (*out)[*n].tag = 0;
    (*n)++;
    return MG_OK;
}

/* End points of the offset of one segment. */
static void seg_offset(const gseg *s, double d, double tol, mg_vec2 *P, mg_vec2 *Q, double *bulge)
{
    if (s->arc) {
        double R2 = s->r + (s->sweep > 0 ? d : -d);
        double k = R2 / s->r;
        P->x = s->c.x + (s->a.x - s->c.x) * k;
        P->y = s->c.y + (s->a.y - s->c.y) * k;
        Q->x = s->c.x + (s->b.x - s->c.x) * k;
        Q->y = s->c.y + (s->b.y - s->c.y) * k;
        *bulge = R2 > tol ? s->bulge : 0.0;
        return;
    }
    mg_vec2 t = mg_seg_tangent(s, 0.0);
    P->x = s->a.x + d * t.y;
    P->y = s->a.y - d * t.x;
    Q->x = s->b.x + d * t.y;
    Q->y = s->b.y - d * t.x;
    *bulge = 0.0;
}

static mg_status raw_offset_loop(const gseg *g, size_t m, double d, double tol, gseg **out,
                                 size_t *n, size_t *cap, mg_error *err)
{
    for (size_t j = 0; j < m; j++) {
        const gseg *s = &g[j], *nx = &g[(j + 1) % m];
        mg_vec2 P, Q, P2, Q2;
        double b, b2;
        seg_offset(s, d, tol, &P, &Q, &b);
        seg_offset(nx, d, tol, &P2, &Q2, &b2);
        mg_status st = push(out, n, cap, P, Q, b, err);
        if (st != MG_OK)
            return st;
        if (hypot(Q.x - P2.x, Q.y - P2.y) <= tol) {
            /* tangent-continuous: close the gap with a tiny line (welded later) */
            st = push(out, n, cap, Q, P2, 0.0, err);
            if (st != MG_OK)
                return st;
            continue;
        }
        mg_vec2 t1 = mg_seg_tangent(s, 1.0), t2 = mg_seg_tangent(nx, 0.0);
        double phi = atan2(t1.x * t2.y - t1.y * t2.x, t1.x * t2.x + t1.y * t2.y);
        /* Near a reversal atan2 cannot tell a tip whose sides just miss (turn
         * +-(pi - delta)) from one whose sides cross within tolerance (-+(pi + delta));
         * a valid shape has such crossings up to delta ~ sqrt(tol * curvature), far
         * above any fixed epsilon. The cap must go round the tip on the offset side:
         * read the turn with the sign of d. Where that reading is wrong (a crack
         * narrower than MG_REVERSAL_ANGLE), the cap lies inside the material (or
         * outside it for d < 0) and the filter drops it; the other join would have
         * been dropped as well. */
        if (MG_PI - fabs(phi) <= MG_REVERSAL_ANGLE && (phi > 0) != (d > 0))
            phi += d > 0 ? 2.0 * MG_PI : -2.0 * MG_PI;
        if ((phi > 0) != (d > 0)) {
            /* An inner corner (the offsets overlap there): every point of a round join
             * but its ends is strictly nearer than |d| to one of the two segments, so
             * the join never bounds the result; join through the vertex instead, whose
             * pieces lie well inside and are always dropped. A round join at a nearly
             * straight inner corner is within the filter's eps of the two offsets it
             * runs back over, is kept, and (an arc, not coincident with them) can make
             * the stitching lose the whole loop: a dilation of 14 vertices with four
             * nearly collinear 0.6 um segments gave area 0. */
            st = push(out, n, cap, Q, s->b, 0.0, err);
            if (st == MG_OK)
                st = push(out, n, cap, s->b, P2, 0.0, err);
            if (st != MG_OK)
                return st;
            continue;
        }
        if (fabs(phi) > MG_PI) {
            /* the arrangement takes arcs of at most a half turn: split the cap */
            mg_vec2 v = s->b, u = {Q.x - v.x, Q.y - v.y};
            double c = cos(0.5 * phi), sn = sin(0.5 * phi);
            mg_vec2 M = {v.x + c * u.x - sn * u.y, v.y + sn * u.x + c * u.y};
            st = push(out, n, cap, Q, M, tan(phi / 8.0), err);
            if (st == MG_OK)
                st = push(out, n, cap, M, P2, tan(phi / 8.0), err);
            if (st != MG_OK)
                return st;
            continue;
        }
        st = push(out, n, cap, Q, P2, tan(phi / 4.0), err);
        if (st != MG_OK)
            return st;
    }
    return MG_OK;
}

mg_status mg_shape_offset(const mg_shape *s, double d, mg_shape *out, mg_error *err)
{
    if (!isfinite(d)) {
        out->loops = NULL;
        out->n = 0;
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "offset distance is not finite");
    }
    mg_shape res = {0};
    if (d == 0.0) {
        mg_status st0 = mg_shape_copy(&res, s, err);
        *out = res;
        return st0;
    }
    gseg *g = NULL, *raw = NULL;
    size_t ng = 0, cap = 0, nr = 0, rcap = 0;
    bvh orig = {0};
    pgrid pg = {0};
    bool use_pg = false;
    double S0 = g2_scale_of_loops(s->loops, s->n);
    mg_status st = shape_oriented_segs(s, 0, S0, &g, &ng, &cap, NULL, err);
    if (st != MG_OK || ng == 0)
        goto done;
    if ((st = pgrid_build_sized(&pg, g, ng, OFF_BAND_ENTRIES, err)) != MG_OK)
        goto done;
    use_pg = !pgrid_crowded(&pg);
    if (!use_pg) {
        pgrid_free(&pg);
        if ((st = bvh_build(&orig, g, ng, err)) != MG_OK)
            goto done;
    }
    double S = fmax(S0, fabs(d));
    double tol = MG_TOL_REL * S;
    rcap = 2 * ng + 16;
    raw = malloc(rcap * sizeof *raw);
    if (!raw) {
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        goto done;
    }
    for (size_t i = 0; i < ng;) {
        size_t j = i;
        while (j < ng && g[j].loop == g[i].loop)
            j++;
        st = raw_offset_loop(g + i, j - i, d, tol, &raw, &nr, &rcap, err);
        if (st != MG_OK)
            goto done;
        i = j;
    }
    off_user u = {g, use_pg ? &pg : NULL, &orig, d, MG_PROBE_FACTOR * tol, SIZE_MAX};
    st = arr_run(raw, nr, tol, off_classify, &u, false, &res, err);
done:
    bvh_free(&orig);
    pgrid_free(&pg);
    free(g);
    free(raw);
    if (st != MG_OK)
        mg_shape_free(&res);
    *out = res; /* written last: out may alias s */
    return st;
}

/* Validate a morphology radius; on failure `out` is written empty (it always is written). */
static mg_status check_r(double r, mg_shape *out, mg_error *err)
{
    if (isfinite(r) && r >= 0)
        return MG_OK;
    out->loops = NULL;
    out->n = 0;
    return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "radius must be finite and >= 0 (got %g)", r);
}

mg_status mg_shape_erode(const mg_shape *s, double r, mg_shape *out, mg_error *err)
{
    mg_status st = check_r(r, out, err);
    if (st != MG_OK)
        return st;
    return mg_shape_offset(s, -r, out, err);
}

mg_status mg_shape_dilate(const mg_shape *s, double r, mg_shape *out, mg_error *err)
{
    mg_status st = check_r(r, out, err);
    if (st != MG_OK)
        return st;
    return mg_shape_offset(s, r, out, err);
}

static mg_status two_step(const mg_shape *s, double d1, double d2, mg_shape *out, mg_error *err)
{
    mg_shape tmp = {0}, res = {0};
    mg_status st = mg_shape_offset(s, d1, &tmp, err);
    if (st == MG_OK)
        st = mg_shape_offset(&tmp, d2, &res, err);
    mg_shape_free(&tmp);
    *out = res;
    return st;
}

mg_status mg_shape_open(const mg_shape *s, double r, mg_shape *out, mg_error *err)
{
    mg_status st = check_r(r, out, err);
    if (st != MG_OK)
        return st;
    if (r == 0)
        return mg_shape_offset(s, 0.0, out, err);
    return two_step(s, -r, r, out, err);
}

mg_status mg_shape_close(const mg_shape *s, double r, mg_shape *out, mg_error *err)
{
    mg_status st = check_r(r, out, err);
    if (st != MG_OK)
        return st;
    if (r == 0)
        return mg_shape_offset(s, 0.0, out, err);
    return two_step(s, r, -r, out, err);
}

mg_status mg_shape_mill_path(const mg_shape *s, double r, mg_shape *out, mg_error *err)
{
    return mg_shape_erode(s, r, out, err);
}
