/* The exact millability test (Proposition 1.1) of every cut of an evaluated joint. */
#include "an_internal.h"

#include <stdlib.h>
#include <string.h>

void mg_mill_report_free(mg_mill_report *r)
{
    if (!r)
        return;
    free(r->cuts);
    r->cuts = NULL;
    r->ncuts = 0;
}

/* convex hull (monotone chain), CCW; returns the count */

/* Projection of the part's stock box along the cut normal, in the cut's 2D frame, and
 * the stock's extent along the normal. */
/* The corners of the part's stock box in frame f (x, y, z); its extent along f's normal. */

/* The union, in cut ci's 2D frame, of the profiles of the part's other cuts that remove
 * everything in every slice of ci between its floor and ztop: cuts from the same
 * direction reaching at least as deep, and cuts from the opposite direction reaching
 * up to ztop. */
mg_status an_cover_cuts(const mg_eval_part *p, size_t ci, double ztop, mg_shape *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    const mg_prism *c = &p->cuts[ci];
    mg_shape tmp = {0};
    mg_status st = MG_OK;
    for (size_t k = 0; k < p->ncuts && !st; k++) {
        if (k == ci)
            continue;
        const mg_prism *o = &p->cuts[k];
        double nn = mg_v3_dot(o->frame.n, c->frame.n);
        if (o->shape.n == 0 || fabs(nn) < 1 - 1e-9)
            continue;
        mg_vec3 d = mg_v3_sub(o->frame.origin, c->frame.origin);
        double ztol = 1e-9 * (1 + fabs(c->zlo) + fabs(ztop));
        if (nn > 0) {
            /* same direction: free in every slice of c when it reaches as deep */
            double floor2 = mg_v3_dot(d, c->frame.n) + o->zlo;
            if (floor2 > c->zlo + ztol)
                continue;
        } else {
            /* opposite direction: free when it removes everything from c's floor up to
             * the stock top (z_c <= (o2 - o1).n + depth2) */
            double reach = mg_v3_dot(d, c->frame.n) - o->zlo;
            if (reach < ztop - ztol)
                continue;
        }
        double A[2][2] = {{mg_v3_dot(o->frame.u, c->frame.u), mg_v3_dot(o->frame.v, c->frame.u)},
                          {mg_v3_dot(o->frame.u, c->frame.v), mg_v3_dot(o->frame.v, c->frame.v)}};
        mg_vec2 t = {mg_v3_dot(d, c->frame.u), mg_v3_dot(d, c->frame.v)};
        st = mg_shape_affine(&o->shape, A, t, 0, &tmp, err);
        if (!st)
            st = an_bool_acc(out, &tmp, MG_BOOL_UNION, err);
        mg_shape_free(&tmp);
    }
    if (st)
        mg_shape_free(out);
    return st;
}

/* The test of one cut. */
static mg_status test_cut(const mg_eval *a, size_t pi, size_t ci, double radius, double eps,
                          mg_cut_mill *res, mg_error *err)
{
    const mg_eval_part *p = &a->parts[pi];
    const mg_prism *c = &p->cuts[ci];
    memset(res, 0, sizeof *res);
    res->part = pi;
    res->cut = ci;
    res->nesting = true;
    double rt = isnan(radius) ? mg_cut_radius(a->joint, &p->src->cuts[ci], a->radius) : radius;
    res->radius = rt;
    res->millable = true;
    res->where = mg_frame_to_world(&c->frame, 0, 0, 0);
    if (!(rt > 0) || c->shape.n == 0)
        return MG_OK;
    mg_shape sp = {0}, freeset = {0}, big = {0}, tmp = {0}, open = {0}, resid = {0};
    double ztop, zbot;
    mg_status st = mg_eval_stock_projection(p, &c->frame, &sp, &ztop, &zbot, err);
    if (st)
        goto out;
    if (ztop < c->zlo) /* the cut removes nothing from the stock */
        goto out;
    /* free space: the profile, everything outside the stock's projection, and the profiles
     * of the same part's cuts from the same direction reaching at least as deep */
    mg_bbox2 b1 = mg_shape_bbox(&sp), b2 = c->bbox;
    double m = 4 * rt + 1;
    st = mg_shape_rect(fmin(b1.minx, b2.minx) - m, fmin(b1.miny, b2.miny) - m, fmax(b1.maxx, b2.maxx) + m,
                       fmax(b1.maxy, b2.maxy) + m, &big, err);
    if (!st)
        st = an_bool(&big, &sp, MG_BOOL_DIFFERENCE, &freeset, err);
    if (!st)
        st = an_bool_acc(&freeset, &c->shape, MG_BOOL_UNION, err);
    if (!st)
        st = an_cover_cuts(p, ci, ztop, &tmp, err);
    if (!st)
        st = an_bool_acc(&freeset, &tmp, MG_BOOL_UNION, err);
    mg_shape_free(&tmp);
    if (!st)
        st = mg_shape_open(&freeset, rt, &open, err);
    if (!st)
        st = an_bool(&c->shape, &open, MG_BOOL_DIFFERENCE, &tmp, err);
    if (!st)
        st = an_bool(&tmp, &sp, MG_BOOL_INTERSECTION, &resid, err);
    mg_shape_free(&tmp);
    if (st || resid.n == 0)
        goto out;
    {
        double best = 0;
        mg_vec2 bp = {0, 0};
        bool have = false;
        mg_bbox2 rb = mg_shape_bbox(&resid);
        double diag = hypot(rb.maxx - rb.minx, rb.maxy - rb.miny);
        for (size_t l = 0; l < resid.n; l++)
            for (size_t i = 0; i < resid.loops[l].n; i++) {
                mg_vec2 q = {resid.loops[l].v[i].x, resid.loops[l].v[i].y};
                double dv = open.n ? mg_shape_sdf(&open, q, NULL) : diag;
                if (!have || dv > best) {
                    best = dv;
                    bp = q;
                    have = true;
                }
            }
        mg_sample *sm = NULL;
        size_t ns = 0;
        double spacing = fmin(0.05, rt / 16);
        st = mg_shape_sample(&resid, spacing, &sm, &ns, err);
        for (size_t k = 0; k < ns && !st; k++) {
            double dv = open.n ? mg_shape_sdf(&open, sm[k].p, NULL) : diag;
            if (!have || dv > best) {
                best = dv;
                bp = sm[k].p;
                have = true;
            }
        }
        free(sm);
        if (best < 0)
            best = 0;
        res->max_deviation = best;
        res->millable = best <= eps;
        double zt = fmin(ztop, isfinite(c->zhi) ? c->zhi : ztop);
        double zm = 0.5 * (fmax(c->zlo, zbot) + zt);
        res->where = mg_frame_to_world(&c->frame, bp.x, bp.y, zm);
    }
out:
    mg_shape_free(&sp);
    mg_shape_free(&freeset);
    mg_shape_free(&big);
    mg_shape_free(&tmp);
    mg_shape_free(&open);
    mg_shape_free(&resid);
    return st;
}

mg_status mg_millability(const mg_eval *a, double radius, double eps, mg_mill_report *out,
                         mg_error *err)
{
    memset(out, 0, sizeof *out);
    if (!(eps > 0))
        eps = MG_MILL_EPS_DEFAULT;
    out->eps = eps;
    size_t n = 0;
    for (size_t i = 0; i < a->nparts; i++)
        n += a->parts[i].ncuts;
    out->cuts = calloc(n ? n : 1, sizeof *out->cuts);
    mg_status *sts = calloc(n ? n : 1, sizeof *sts);
    mg_error *errs = calloc(n ? n : 1, sizeof *errs);
    size_t *pidx = calloc(n ? n : 1, sizeof *pidx), *cidx = calloc(n ? n : 1, sizeof *cidx);
    mg_status st = MG_OK;
    if (!out->cuts || !sts || !errs || !pidx || !cidx) {
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        goto done;
    }
    out->ncuts = n;
    for (size_t i = 0, k = 0; i < a->nparts; i++)
        for (size_t c = 0; c < a->parts[i].ncuts; c++, k++) {
            pidx[k] = i;
            cidx[k] = c;
        }
#pragma omp parallel for schedule(dynamic, 1)
    for (long k = 0; k < (long)n; k++)
        sts[k] = test_cut(a, pidx[k], cidx[k], radius, eps, &out->cuts[k], &errs[k]);
    out->millable = true;
    for (size_t k = 0; k < n; k++) {
        if (sts[k]) {
            st = sts[k];
            if (err)
                *err = errs[k];
            break;
        }
        if (!out->cuts[k].millable)
            out->millable = false;
    }
done:
    free(sts);
    free(errs);
    free(pidx);
    free(cidx);
    if (st)
        mg_mill_report_free(out);
    return st;
}
