/* A part of a joint under simulation: its stock and its model from the one evaluator. */
#include "gc_internal.h"

#include "migumi/eval.h"
#include "migumi/mxg.h"

#include <omp.h>
#include <stdio.h>
#include <stdlib.h>

#include <math.h>
#include <string.h>

/* Stock or model intervals along an axis line, clipped. */
typedef struct part_ctx {
    const mg_eval_part *p;
    const mg_stock *stock; /* --stock or the part's box or cylinder; NULL: ask the evaluator */
    const mg_stock *own;   /* the part's box or cylinder (NULL: ask the evaluator) */
    mg_vec3 *cut_lo, *cut_hi; /* part-frame boxes of the cut prisms within the stock's box */
    mg_eval_scratch *scratch; /* one per OpenMP thread: the evaluator's line cache lives in it */
    int nscratch;
} part_ctx;

/* A given box or cylinder stock along an axis line. */
static mg_status given_stock(const mg_stock *s, mg_vec3 p0, mg_vec3 d, double t0, double t1, mg_ivals *out,
                             mg_error *err)
{
    double a = t0, b = t1;
    if (s->kind == MG_STOCK_BOX) {
        for (int k = 0; k < 3; k++) {
            double dk = mg_v3_get(d, k), pk = mg_v3_get(p0, k), lo = mg_v3_get(s->min, k), hi = mg_v3_get(s->max, k);
            if (dk != 0) {
                a = fmax(a, fmin((lo - pk) / dk, (hi - pk) / dk));
                b = fmin(b, fmax((lo - pk) / dk, (hi - pk) / dk));
            } else if (pk < lo || pk > hi) {
                return MG_OK;
            }
        }
    } else {
        /* |(q - base) x axis| <= radius, 0 <= (q - base).axis <= length */
        mg_vec3 w = mg_v3_sub(p0, s->base), ax = s->axis;
        double wa = mg_v3_dot(w, ax), da = mg_v3_dot(d, ax);
        mg_vec3 wp = mg_v3_sub(w, mg_v3_scale(ax, wa)), dp = mg_v3_sub(d, mg_v3_scale(ax, da));
        double A = mg_v3_dot(dp, dp), B = mg_v3_dot(wp, dp), C = mg_v3_dot(wp, wp) - s->radius * s->radius;
        if (A < 1e-18) {
            if (C > 0)
                return MG_OK;
        } else {
            double disc = B * B - A * C;
            if (disc < 0)
                return MG_OK;
            a = fmax(a, (-B - sqrt(disc)) / A);
            b = fmin(b, (-B + sqrt(disc)) / A);
        }
        if (fabs(da) > 1e-18) {
            double u = -wa / da, v = (s->length - wa) / da;
            a = fmax(a, fmin(u, v));
            b = fmin(b, fmax(u, v));
        } else if (wa < 0 || wa > s->length) {
            return MG_OK;
        }
    }
    return b > a ? mg_ivals_push(out, a, b, err) : MG_OK;
}

static mg_status stock_fn(void *ctx, mg_vec3 p0, mg_vec3 d, double t0, double t1, mg_ivals *out, mg_error *err)
{
    const part_ctx *c = ctx;
    if (c->stock)
        return given_stock(c->stock, p0, d, t0, t1, out, err);
    mg_ivals raw = {0}, tmp = {0};
    mg_status st = mg_prism_line(&c->p->stock, p0, d, &raw, err);
    for (size_t i = 0; st == MG_OK && i < raw.n; i++) {
        double a = fmax(raw.t[2 * i], t0), b = fmin(raw.t[2 * i + 1], t1);
        if (b > a)
            st = mg_ivals_push(out, a, b, err);
    }
    mg_ivals_free(&raw);
    mg_ivals_free(&tmp);
    return st;
}

static mg_status stock_fn(void *ctx, mg_vec3 p0, mg_vec3 d, double t0, double t1, mg_ivals *out, mg_error *err);

/* Whether the axis line p0 + t d (d a unit axis) meets some cut prism's box. */
static bool meets_a_cut(const part_ctx *c, mg_vec3 p0, mg_vec3 d)
{
    int k = d.x != 0 ? 0 : d.y != 0 ? 1 : 2;
    for (size_t i = 0; i < c->p->ncuts; i++) {
        bool in = true;
        for (int a = 0; a < 3 && in; a++)
            if (a != k)
                in = mg_v3_get(p0, a) >= mg_v3_get(c->cut_lo[i], a) && mg_v3_get(p0, a) <= mg_v3_get(c->cut_hi[i], a);
        if (in)
            return true;
    }
    return false;
}

static mg_status model_fn(void *ctx, mg_vec3 p0, mg_vec3 d, double t0, double t1, mg_ivals *out, mg_error *err)
{
    const part_ctx *c = ctx;
    /* A line that meets no cut sees the stock alone (a part is its stock minus its cuts). */
    if (c->cut_lo && !meets_a_cut(c, p0, d)) {
        part_ctx own = *c;
        own.stock = c->own; /* the model's stock is the part's, whatever the blank */
        return stock_fn(&own, p0, d, t0, t1, out, err);
    }
    int t = omp_get_thread_num();
    if (c->scratch && t < c->nscratch)
        return mg_eval_part_line_local(c->p, p0, d, t0, t1, out, &c->scratch[t], err);
    mg_eval_scratch s;
    memset(&s, 0, sizeof s);
    mg_status st = mg_eval_part_line_local(c->p, p0, d, t0, t1, out, &s, err);
    mg_eval_scratch_free(&s);
    return st;
}

static double dist_fn(void *ctx, mg_vec3 p)
{
    const part_ctx *c = ctx;
    return mg_eval_part_sdf_local(c->p, p, NULL);
}

/* Part-frame boxes of the cut prisms (shape box x [zlo, zhi], zhi clipped to the box
 * [lo, hi]), grown by 1e-6 mm. Without memory the cull is skipped. */
static void cut_boxes(part_ctx *c, mg_vec3 lo, mg_vec3 hi)
{
    size_t n = c->p->ncuts;
    c->cut_lo = malloc((n ? n : 1) * sizeof *c->cut_lo);
    c->cut_hi = malloc((n ? n : 1) * sizeof *c->cut_hi);
    if (!c->cut_lo || !c->cut_hi) {
        free(c->cut_lo);
        free(c->cut_hi);
        c->cut_lo = c->cut_hi = NULL;
        return;
    }
    for (size_t i = 0; i < n; i++) {
        const mg_prism *pr = &c->p->cuts[i];
        double ztop = -INFINITY;
        for (int q = 0; q < 8; q++) {
            mg_vec3 b = {(q & 1) ? hi.x : lo.x, (q & 2) ? hi.y : lo.y, (q & 4) ? hi.z : lo.z};
            ztop = fmax(ztop, mg_frame_to_local(&pr->frame, b).z);
        }
        mg_vec3 a = {INFINITY, INFINITY, INFINITY}, z = {-INFINITY, -INFINITY, -INFINITY};
        double zhi = fmin(pr->zhi, ztop), zlo = pr->zlo;
        if (pr->bbox.minx > pr->bbox.maxx || zlo > zhi) { /* removes nothing within the box */
            c->cut_lo[i] = mg_v3(INFINITY, INFINITY, INFINITY);
            c->cut_hi[i] = mg_v3(-INFINITY, -INFINITY, -INFINITY);
            continue;
        }
        for (int q = 0; q < 8; q++) {
            mg_vec3 w = mg_frame_to_world(&pr->frame, (q & 1) ? pr->bbox.maxx : pr->bbox.minx,
                                          (q & 2) ? pr->bbox.maxy : pr->bbox.miny, (q & 4) ? zhi : zlo);
            a = mg_v3_min(a, w);
            z = mg_v3_max(z, w);
        }
        c->cut_lo[i] = mg_v3_sub(a, mg_v3(1e-6, 1e-6, 1e-6));
        c->cut_hi[i] = mg_v3_add(z, mg_v3(1e-6, 1e-6, 1e-6));
    }
}

mg_status mg_simulate_part(const mg_eval_part *p, const mg_stock *stock, mg_gcode *const *files,
                           const mg_gc_setup *setups, size_t n, const mg_sim_opts *o, mg_sim_verdict *out,
                           mg_sim **sim_out, mg_sim **model_out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    /* Boxes and cylinders are intersected here directly; other stocks by the evaluator. */
    const mg_stock *own = &p->src->stock;
    bool simple = own->kind == MG_STOCK_BOX || own->kind == MG_STOCK_CYLINDER;
    part_ctx c = {p, stock ? stock : simple ? own : NULL, simple ? own : NULL, NULL, NULL, NULL, 0};
    mg_sim *sim = NULL, *model = NULL;
    mg_vec3 lo = p->lo, hi = p->hi;
    if (stock)
        mg_stock_bbox(stock, &lo, &hi);
    cut_boxes(&c, lo, hi);
    c.nscratch = omp_get_max_threads();
    c.scratch = calloc((size_t)c.nscratch, sizeof *c.scratch); /* NULL: one scratch per query */
    mg_status st = mg_sim_new(lo, hi, o, stock_fn, &c, &sim, err);
    for (size_t i = 0; st == MG_OK && i < n; i++) {
        st = mg_sim_run(sim, files[i], &setups[i], &out->rep, err);
        out->tool_radius = isfinite(setups[i].tool_radius) ? setups[i].tool_radius : o->tool_radius;
    }
    if (st == MG_OK)
        st = gc_sim_new(lo, hi, o, model_fn, &c, false, &model, err); /* its volume comes from the comparison */
    if (st == MG_OK)
        st = mg_sim_compare_model(sim, model, dist_fn, &c, &out->cmp, err);
    if (st == MG_OK) {
        out->stock_volume = mg_sim_stock_volume(sim);
        out->removed_volume = out->stock_volume - out->cmp.sim_volume;
        out->volume_error = out->cmp.model_volume > 0
                                ? (out->cmp.sim_volume - out->cmp.model_volume) / out->cmp.model_volume
                                : 0.0;
    }
    if (st == MG_OK && sim_out) {
        *sim_out = sim;
        sim = NULL;
    }
    if (st == MG_OK && model_out) {
        *model_out = model;
        model = NULL;
    }
    mg_sim_free(sim);
    mg_sim_free(model);
    free(c.cut_lo);
    free(c.cut_hi);
    for (int i = 0; c.scratch && i < c.nscratch; i++)
        mg_eval_scratch_free(&c.scratch[i]);
    free(c.scratch);
    return st;
}

bool mg_sim_verdict_ok(const mg_sim_verdict *v, double tol)
{
    return v->cmp.max_gouge <= tol && v->cmp.max_leftover <= tol && v->rep.rapid_in_material.count == 0 &&
           v->rep.fast_plunge.count == 0 && v->rep.too_deep.count == 0;
}

mg_status mg_sim_stock_parse(const char *spec, mg_stock *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    bool box = !strncmp(spec, "box=", 4), cyl = !strncmp(spec, "cylinder=", 9);
    if (!box && !cyl)
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "--stock expects box=X0,Y0,Z0,X1,Y1,Z1 or "
                       "cylinder=BX,BY,BZ,AX,AY,AZ,RADIUS,LENGTH, got '%s'", spec);
    const char *p = spec + (box ? 4 : 9);
    int want = box ? 6 : 8;
    double v[8];
    for (int i = 0; i < want; i++) {
        char *end = NULL;
        v[i] = strtod(p, &end);
        if (end == p || !isfinite(v[i]) || fabs(v[i]) > 1e6 || (i + 1 < want ? *end != ',' : *end != '\0'))
            return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "--stock: expected %d numbers separated by commas in '%s'",
                           want, spec);
        p = end + 1;
    }
    if (box) {
        out->kind = MG_STOCK_BOX;
        out->min = mg_v3(fmin(v[0], v[3]), fmin(v[1], v[4]), fmin(v[2], v[5]));
        out->max = mg_v3(fmax(v[0], v[3]), fmax(v[1], v[4]), fmax(v[2], v[5]));
        if (!(out->max.x > out->min.x && out->max.y > out->min.y && out->max.z > out->min.z))
            return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "--stock box is empty");
        return MG_OK;
    }
    out->kind = MG_STOCK_CYLINDER;
    out->base = mg_v3(v[0], v[1], v[2]);
    mg_vec3 a = mg_v3(v[3], v[4], v[5]);
    double l = mg_v3_len(a);
    if (!(l > 0) || !(v[6] > 0) || !(v[7] > 0))
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "--stock cylinder needs a non-zero axis, radius and length");
    out->axis = mg_v3_scale(a, 1.0 / l);
    out->radius = v[6];
    out->length = v[7];
    return MG_OK;
}
