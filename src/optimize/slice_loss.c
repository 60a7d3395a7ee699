/* Slice-problem losses with exact gradients (see docs/optimize.md).
 *
 *   P_k(x) SDF  = max( sdf_Fk(x), max_{i in k} (r_i - sdf_gi(x)) )    (min/max pseudo-SDF)
 *   L_S  = sum_a sum_{x in dC_i, i in a, coupled}  ds * (min_{b != a} SDF_Pb(x))^2
 *   L_P  = sum_i sum_{x in dg_i, wall coupled}     w(x) ds * (sdf_gj(x) - (r_i + r_j + c))^2
 *          w(x): entropy down-weighting of ambiguous samples, 3+ parts (slice_entropy.h)
 *   L_occ= sum_a sum_{x in grid G_a}  h^2 * (sigmoid(-alpha SDF_Pa(x)) - O_a(x))^2
 *   L_B  = sum_a sum_{y in frozen interfaces of a} ds * sum_{i in a} max(0, r_i - sdf_gi(y))^2
 *   L_F  = sum_a sum_{x on walls of a, not coupled} h * sdf_Da(x)^2   (free walls stay on the design)
 *
 * Derivatives: every contribution is evaluated once more in forward-mode dual numbers
 * (optimize/dual.h) over the <= 13 scalars it depends on: the sample's own segment
 * (5) or vertex corner (8) and the witness segment (5) of the distance it is measured
 * against. The nearest-point parameter of a distance is held fixed (envelope theorem),
 * which makes the derivative of the exact distance exact; the discrete sample layout
 * (counts per segment, filters, nearest-feature choice) is piecewise constant. A weighted
 * L_P sample (3+ parts) also depends on the witness segments of its k candidate
 * distances; those parts of its derivative are scattered one candidate at a time. */
#include "optimize/opt_internal.h"
#include "optimize/slice_ctx.h"
#include "optimize/slice_entropy.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void mg_opt_options_default(mg_opt_options *o)
{
    memset(o, 0, sizeof *o);
    o->lr = 0.09;
    o->unit_mm = 30.0;
    o->beta1 = 0.9;
    o->beta2 = 0.999;
    o->adam_eps = 1e-8;
    o->weight_decay = 0.01;
    o->lr_final = 0.1;
    o->iterations = 250;
    o->r_start = 0.5;
    o->ramp = 0.6;
    o->lambda_s = 1.0;
    o->lambda_p = 1.0;
    o->lambda_occ = 0.1;
    o->lambda_b = 50.0;
    o->lambda_free = 1.0;
    o->clearance = 0.0;
    o->contact = 0.3;
    o->max_halvings = 8;
    o->entropy_threshold = 0.5;
}

void mg_slice_problem_free(mg_slice_problem *p)
{
    if (!p)
        return;
    for (size_t k = 0; k < p->nparts; k++)
        mg_shape_free(&p->parts[k].fixed);
    for (size_t i = 0; i < p->ncuts; i++) {
        mg_shape_free(&p->cuts[i].design);
        mg_shape_free(&p->cuts[i].path);
    }
    free(p->parts);
    free(p->cuts);
    memset(p, 0, sizeof *p);
}

size_t mg_slice_nvars(const mg_slice_problem *p)
{
    size_t n = 0;
    for (size_t i = 0; i < p->ncuts; i++) {
        if (p->cuts[i].frozen)
            continue;
        for (size_t l = 0; l < p->cuts[i].path.n; l++)
            n += 3 * p->cuts[i].path.loops[l].n;
    }
    return n;
}

void mg_slice_get_vars(const mg_slice_problem *p, double *x)
{
    size_t k = 0;
    for (size_t i = 0; i < p->ncuts; i++) {
        if (p->cuts[i].frozen)
            continue;
        const mg_shape *s = &p->cuts[i].path;
        for (size_t l = 0; l < s->n; l++)
            for (size_t v = 0; v < s->loops[l].n; v++) {
                x[k++] = s->loops[l].v[v].x;
                x[k++] = s->loops[l].v[v].y;
                x[k++] = s->loops[l].v[v].bulge;
            }
    }
}

void mg_slice_set_vars(mg_slice_problem *p, const double *x)
{
    size_t k = 0;
    for (size_t i = 0; i < p->ncuts; i++) {
        if (p->cuts[i].frozen)
            continue;
        mg_shape *s = &p->cuts[i].path;
        for (size_t l = 0; l < s->n; l++)
            for (size_t v = 0; v < s->loops[l].n; v++) {
                s->loops[l].v[v].x = x[k++];
                s->loops[l].v[v].y = x[k++];
                s->loops[l].v[v].bulge = x[k++];
            }
    }
}

/* The variable layout (first loop of every cut, first variable of every loop) from the
 * problem's current paths; called again after a path was rebuilt with another topology. */
mg_status sctx_layout(sctx *c)
{
    const mg_slice_problem *p = c->p;
    size_t nl = 0;
    for (size_t i = 0; i < p->ncuts; i++)
        nl += p->cuts[i].path.n;
    free(c->lfirst);
    free(c->lbase);
    c->lfirst = calloc(p->ncuts + 1, sizeof *c->lfirst);
    c->lbase = calloc(nl + 1, sizeof *c->lbase);
    if (!c->lfirst || !c->lbase)
        return MG_ERR_NOMEM;
    size_t li = 0;
    long vb = 0;
    for (size_t i = 0; i < p->ncuts; i++) {
        c->lfirst[i] = li;
        for (size_t l = 0; l < p->cuts[i].path.n; l++) {
            if (p->cuts[i].frozen) {
                c->lbase[li++] = -1;
            } else {
                c->lbase[li++] = vb;
                vb += 3 * (long)p->cuts[i].path.loops[l].n;
            }
        }
    }
    c->nvars = (size_t)vb;
    return MG_OK;
}

/* ---------------------------------------------------------------- context ---- */

static mg_bbox2 shape_box(const mg_shape *s)
{
    mg_bbox2 b = {HUGE_VAL, HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    for (size_t l = 0; l < s->n; l++) {
        const mg_loop *lp = &s->loops[l];
        for (size_t i = 0; i < lp->n; i++) {
            mg_vertex a = lp->v[i], c = lp->v[(i + 1) % lp->n];
            for (int k = 0; k <= 8; k++) {
                mg_vec2 q = pseg_point(a, c, k / 8.0);
                b.minx = fmin(b.minx, q.x);
                b.miny = fmin(b.miny, q.y);
                b.maxx = fmax(b.maxx, q.x);
                b.maxy = fmax(b.maxy, q.y);
            }
        }
    }
    return b;
}

double sctx_design_sdf(const sctx *c, size_t b, mg_vec2 x)
{
    const mg_slice_problem *p = c->p;
    double v = oshape_sdf(&p->parts[b].fixed, x, NULL);
    for (size_t j = 0; j < p->ncuts; j++) {
        if (p->cuts[j].part != b || p->cuts[j].design.n == 0)
            continue;
        double w = -oshape_sdf(&p->cuts[j].design, x, NULL);
        if (w > v)
            v = w;
    }
    return v;
}

double sctx_part_sdf(const sctx *c, size_t b, mg_vec2 x, pwit *pw)
{
    const mg_slice_problem *p = c->p;
    owit w;
    double v = oshape_sdf(&p->parts[b].fixed, x, &w);
    if (pw) {
        pw->part = b;
        pw->comp = -1;
        pw->w = w;
    }
    for (size_t j = 0; j < p->ncuts; j++) {
        if (p->cuts[j].part != b || p->cuts[j].path.n == 0)
            continue;
        double s = oshape_sdf(&p->cuts[j].path, x, &w);
        double e = c->rad[j] - s;
        if (e > v) {
            v = e;
            if (pw) {
                pw->comp = (long)j;
                pw->w = w;
            }
        }
    }
    return v;
}

/* Dual parameters of segment `seg` of loop `loop` of a cut path (cut >= 0) or of a fixed
 * shape (cut < 0), using tangent slots slot0..slot0+4 for the cut's variables. */
void sctx_dseg(const sctx *c, const mg_shape *s, long cut, size_t loop, size_t seg, int slot0, dseg *out,
               long slotvar[MG_DN])
{
    const mg_loop *l = &s->loops[loop];
    size_t sb = (seg + 1) % l->n;
    mg_vertex a = l->v[seg], b = l->v[sb];
    long base = cut >= 0 ? c->lbase[c->lfirst[cut] + loop] : -1;
    if (base < 0) {
        out->ax = dn_c(a.x);
        out->ay = dn_c(a.y);
        out->bx = dn_c(b.x);
        out->by = dn_c(b.y);
        out->bu = dn_c(a.bulge);
        for (int k = 0; k < 5; k++)
            slotvar[slot0 + k] = -1;
        return;
    }
    long ia = base + 3 * (long)seg, ib = base + 3 * (long)sb;
    out->ax = dn_var(a.x, slot0);
    out->ay = dn_var(a.y, slot0 + 1);
    out->bx = dn_var(b.x, slot0 + 2);
    out->by = dn_var(b.y, slot0 + 3);
    out->bu = dn_var(a.bulge, slot0 + 4);
    slotvar[slot0] = ia;
    slotvar[slot0 + 1] = ia + 1;
    slotvar[slot0 + 2] = ib;
    slotvar[slot0 + 3] = ib + 1;
    slotvar[slot0 + 4] = ia + 2;
}

/* SDF of a part as a dual number from its witness; uses target slots 8..12. */
dn sctx_part_sdf_dual(const sctx *c, const pwit *pw, dn x, dn y, long slotvar[MG_DN])
{
    const mg_slice_problem *p = c->p;
    dseg S;
    if (pw->comp < 0) {
        sctx_dseg(c, &p->parts[pw->part].fixed, -1, pw->w.loop, pw->w.seg, 8, &S, slotvar);
        return owit_sdf_dual(&pw->w, &S, x, y);
    }
    size_t j = (size_t)pw->comp;
    sctx_dseg(c, &p->cuts[j].path, (long)j, pw->w.loop, pw->w.seg, 8, &S, slotvar);
    return dn_sub(dn_c(c->rad[j]), owit_sdf_dual(&pw->w, &S, x, y));
}

static void acc(sctx *c, double *sum, double lambda, dn f, const long slotvar[MG_DN])
{
    *sum += f.v;
    if (!c->grad)
        return;
    double w = lambda * c->weight;
    for (int k = 0; k < MG_DN; k++)
        if (slotvar[k] >= 0)
            c->grad[slotvar[k]] += w * f.d[k];
}

mg_status sctx_init(sctx *c, const mg_slice_problem *p, const mg_opt_options *o, mg_error *err)
{
    memset(c, 0, sizeof *c);
    c->p = p;
    c->o = *o;
    c->weight = p->weight > 0.0 ? p->weight : 1.0;
    double rmax = 0.0;
    for (size_t i = 0; i < p->ncuts; i++) {
        if (p->cuts[i].part >= p->nparts)
            return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "slice cut %zu names part %zu of %zu", i,
                           p->cuts[i].part, p->nparts);
        if (!(p->cuts[i].radius >= 0.0) || !isfinite(p->cuts[i].radius))
            return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "slice cut %zu has an invalid radius", i);
        rmax = fmax(rmax, p->cuts[i].radius);
    }
    if (!(rmax > 0.0))
        rmax = 1.0;
    c->rmax = rmax;
    c->spacing = o->spacing > 0.0 ? o->spacing : rmax / 8.0;
    c->cell = o->grid > 0.0 ? o->grid : rmax / 4.0;
    c->alpha = o->alpha > 0.0 ? o->alpha : 4.0 / c->cell;
    c->omega = o->omega > 0.0 ? o->omega : 1.5 * rmax;
    c->contact = o->contact > 0.0 ? o->contact : 0.3;
    c->tol = 1e-7 * (1.0 + rmax);
    c->rad = calloc(p->ncuts + 1, sizeof *c->rad);
    if (!c->rad || sctx_layout(c) != MG_OK) {
        sctx_free(c);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    for (size_t i = 0; i < p->ncuts; i++)
        c->rad[i] = p->cuts[i].radius;

    /* Occupancy grid: cells near the design interface of part a with another part. */
    size_t cap = 0;
    for (size_t a = 0; a < p->nparts; a++) {
        mg_bbox2 bb = shape_box(&p->parts[a].fixed);
        if (!(bb.maxx >= bb.minx))
            continue;
        double h = c->cell;
        long nx = (long)ceil((bb.maxx - bb.minx) / h), ny = (long)ceil((bb.maxy - bb.miny) / h);
        if ((double)nx * (double)ny > 2e7) {
            sctx_free(c);
            return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "occupancy grid cell %g mm is too small", h);
        }
        for (long iy = 0; iy < ny; iy++)
            for (long ix = 0; ix < nx; ix++) {
                mg_vec2 x = {bb.minx + ((double)ix + 0.5) * h, bb.miny + ((double)iy + 0.5) * h};
                double da = sctx_design_sdf(c, a, x);
                if (fabs(da) > c->omega)
                    continue;
                bool near = false;
                for (size_t b = 0; b < p->nparts && !near; b++)
                    if (b != a && fabs(sctx_design_sdf(c, b, x)) <= c->omega)
                        near = true;
                if (!near)
                    continue;
                if (c->nocc == cap) {
                    size_t nc = cap ? 2 * cap : 256;
                    occ_pt *q = realloc(c->occ, nc * sizeof *q);
                    if (!q) {
                        sctx_free(c);
                        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
                    }
                    c->occ = q;
                    cap = nc;
                }
                c->occ[c->nocc].x = x;
                c->occ[c->nocc].part = a;
                c->occ[c->nocc].target = da < 0.0 ? 1.0 : 0.0;
                c->nocc++;
            }
    }

    /* Frozen interfaces: samples of dF_a kept by the design (not inside a design cut of
     * a) with another part's design right across (within `contact`). */
    cap = 0;
    for (size_t a = 0; a < p->nparts; a++) {
        mg_sample *sm = NULL;
        size_t ns = 0;
        if (p->parts[a].fixed.n == 0)
            continue;
        mg_status st = mg_shape_sample(&p->parts[a].fixed, c->spacing, &sm, &ns, err);
        if (st != MG_OK) {
            sctx_free(c);
            return st;
        }
        for (size_t k = 0; k < ns; k++) {
            mg_vec2 y = sm[k].p;
            bool kept = true;
            for (size_t j = 0; j < p->ncuts && kept; j++)
                if (p->cuts[j].part == a && p->cuts[j].design.n &&
                    oshape_sdf(&p->cuts[j].design, y, NULL) < -c->tol)
                    kept = false;
            if (!kept)
                continue;
            mg_vec2 y2 = {y.x + c->contact * sm[k].normal.x, y.y + c->contact * sm[k].normal.y};
            bool across = false;
            for (size_t b = 0; b < p->nparts && !across; b++)
                if (b != a && sctx_design_sdf(c, b, y2) < 0.0)
                    across = true;
            if (!across)
                continue;
            if (c->nfb == cap) {
                size_t nc = cap ? 2 * cap : 256;
                fb_pt *q = realloc(c->fb, nc * sizeof *q);
                if (!q) {
                    free(sm);
                    sctx_free(c);
                    return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
                }
                c->fb = q;
                cap = nc;
            }
            c->fb[c->nfb].y = y;
            c->fb[c->nfb].ds = sm[k].ds;
            c->fb[c->nfb].part = a;
            c->nfb++;
        }
        free(sm);
    }
    return MG_OK;
}

void sctx_free(sctx *c)
{
    free(c->lfirst);
    free(c->lbase);
    free(c->rad);
    free(c->occ);
    free(c->fb);
    memset(c, 0, sizeof *c);
}

/* --------------------------------------------------------------- the terms ---- */

static bool coupled(const sctx *c, size_t a, mg_vec2 x)
{
    for (size_t b = 0; b < c->p->nparts; b++)
        if (b != a && fabs(sctx_design_sdf(c, b, x)) <= c->omega)
            return true;
    return false;
}

/* Is x (on the dilated contour of cut i) a surface point of part a? 0: no, 1: a coupled
 * wall point, 2: a free wall point (no other part's design nearby). */
static int wall_point(const sctx *c, size_t i, mg_vec2 x)
{
    const mg_slice_problem *p = c->p;
    size_t a = p->cuts[i].part;
    if (oshape_dist(&p->cuts[i].path, x) < c->rad[i] - c->tol)
        return 0; /* inside its own dilation: not on the offset contour */
    if (oshape_sdf(&p->parts[a].fixed, x, NULL) > c->tol)
        return 0;
    for (size_t j = 0; j < p->ncuts; j++)
        if (j != i && p->cuts[j].part == a && p->cuts[j].path.n &&
            oshape_sdf(&p->cuts[j].path, x, NULL) < c->rad[j] - c->tol)
            return 0;
    return coupled(c, a, x) ? 1 : 2;
}

/* Design slice SDF of part a as a dual number (fixed shapes: derivative through x only). */
static dn design_sdf_dual(const sctx *c, size_t a, dn x, dn y)
{
    const mg_slice_problem *p = c->p;
    mg_vec2 xp = {x.v, y.v};
    owit w, bw;
    const mg_shape *bs = &p->parts[a].fixed;
    double v = oshape_sdf(bs, xp, &bw), sg = 1.0;
    for (size_t j = 0; j < p->ncuts; j++) {
        if (p->cuts[j].part != a || p->cuts[j].design.n == 0)
            continue;
        double e = -oshape_sdf(&p->cuts[j].design, xp, &w);
        if (e > v) {
            v = e;
            bw = w;
            bs = &p->cuts[j].design;
            sg = -1.0;
        }
    }
    if (!isfinite(v))
        return dn_c(0.0);
    long sv[MG_DN];
    dseg S;
    sctx_dseg(c, bs, -1, bw.loop, bw.seg, 8, &S, sv);
    return dn_scale(owit_sdf_dual(&bw, &S, x, y), sg);
}

static void free_term(sctx *c, size_t a, dn x, dn y, dn ds, long slotvar[MG_DN])
{
    for (int k = 8; k < 13; k++)
        slotvar[k] = -1;
    dn d = design_sdf_dual(c, a, x, y);
    acc(c, &c->t.free_wall, c->o.lambda_free, dn_mul(ds, dn_mul(d, d)), slotvar);
    c->t.n_free++;
}

static void surface_term(sctx *c, size_t a, dn x, dn y, dn ds, long slotvar[MG_DN])
{
    const mg_slice_problem *p = c->p;
    mg_vec2 xp = {x.v, y.v};
    double best = HUGE_VAL;
    pwit bw = {0};
    for (size_t b = 0; b < p->nparts; b++) {
        if (b == a)
            continue;
        pwit w;
        double v = sctx_part_sdf(c, b, xp, &w);
        if (v < best) {
            best = v;
            bw = w;
        }
    }
    if (best == HUGE_VAL)
        return;
    dn d = sctx_part_sdf_dual(c, &bw, x, y, slotvar);
    acc(c, &c->t.surface, c->o.lambda_s, dn_mul(ds, dn_mul(d, d)), slotvar);
    c->t.n_surface++;
}

/* ------------------------------------------ entropy weighting of L_P (3+ parts) ----
 * Options o->entropy_threshold and o->entropy_temp (docs/optimize.md §1.3).
 * Fixed constants (not options): the number of candidates (opposing parts) k, and the
 * width of the smooth ramp of w from 1 (H = threshold) to 0 (H = threshold + ramp). */
#define OPT_ENTROPY_K 2
#define OPT_ENTROPY_RAMP 0.4

void sctx_entropy_params(const sctx *c, opt_entropy *e)
{
    double threshold = c->o.entropy_threshold, temp = c->o.entropy_temp;
    e->k = OPT_ENTROPY_K;
    e->temp = temp > 0.0 ? temp : c->rmax;
    e->threshold = threshold;
    e->ramp = OPT_ENTROPY_RAMP;
}

static bool entropy_on(const opt_entropy *e)
{
    return e && e->k >= 2 && e->temp > 0.0 && e->threshold < 1.0 && e->ramp > 0.0 &&
           isfinite(e->temp) && isfinite(e->threshold) && isfinite(e->ramp);
}

/* Number of parts other than a with a non-empty mill path (cheap, no distances). */
static size_t opposing_parts(const sctx *c, size_t a)
{
    const mg_slice_problem *p = c->p;
    size_t n = 0;
    for (size_t b = 0; b < p->nparts; b++) {
        if (b == a)
            continue;
        for (size_t j = 0; j < p->ncuts; j++)
            if (p->cuts[j].part == b && p->cuts[j].path.n) {
                n++;
                break;
            }
    }
    return n;
}

typedef struct ent_cand {
    double d;  /* unsigned distance to the nearest of the part's mill paths (their curves) */
    double sg; /* sign of the signed distance there: d = sg * sdf */
    size_t cut;
    owit w;
} ent_cand;

/* Weight of mill-path point x of cut i. Fills the candidates (sorted by d, ties by part
 * order) and dw/dd_m; returns w (1 where k_eff < 2). */
static double path_weight_eval(const sctx *c, const opt_entropy *e, size_t i, mg_vec2 x,
                               ent_cand cand[OPT_ENTROPY_KMAX], double dwdd[OPT_ENTROPY_KMAX], size_t *kused,
                               double *hout)
{
    const mg_slice_problem *p = c->p;
    size_t a = p->cuts[i].part;
    size_t kmax = (size_t)(e->k > OPT_ENTROPY_KMAX ? OPT_ENTROPY_KMAX : e->k), nk = 0;
    for (size_t b = 0; b < p->nparts; b++) {
        if (b == a)
            continue;
        ent_cand best = {HUGE_VAL, 1.0, 0, {0}};
        for (size_t j = 0; j < p->ncuts; j++) {
            if (p->cuts[j].part != b || p->cuts[j].path.n == 0)
                continue;
            owit w;
            double v = oshape_sdf(&p->cuts[j].path, x, &w);
            if (fabs(v) < best.d) {
                best.d = fabs(v);
                best.sg = v < 0.0 ? -1.0 : 1.0;
                best.cut = j;
                best.w = w;
            }
        }
        if (!isfinite(best.d))
            continue;
        /* insert into the sorted top-kmax list (after equal distances: part order) */
        size_t pos = nk;
        while (pos > 0 && cand[pos - 1].d > best.d)
            pos--;
        if (pos >= kmax)
            continue;
        size_t last = nk < kmax ? nk : kmax - 1;
        for (size_t q = last; q > pos; q--)
            cand[q] = cand[q - 1];
        cand[pos] = best;
        if (nk < kmax)
            nk++;
    }
    *kused = nk;
    *hout = 0.0;
    for (size_t m = 0; m < nk; m++)
        dwdd[m] = 0.0;
    if (nk < 2)
        return 1.0;
    /* p_m = exp(-(d_m - d_0) / T) / Z, d_0 the smallest: no overflow */
    double T = e->temp, pm[OPT_ENTROPY_KMAX], lp[OPT_ENTROPY_KMAX], z = 0.0;
    for (size_t m = 0; m < nk; m++) {
        pm[m] = exp(-(cand[m].d - cand[0].d) / T);
        z += pm[m];
    }
    double lz = log(z), h = 0.0;
    for (size_t m = 0; m < nk; m++) {
        pm[m] /= z;
        lp[m] = -(cand[m].d - cand[0].d) / T - lz; /* ln p_m, exact even where p_m underflows */
        h -= pm[m] * lp[m];
    }
    double ln_k = log((double)nk);
    double hn = h / ln_k;
    *hout = hn;
    double u = (hn - e->threshold) / e->ramp;
    if (u <= 0.0)
        return 1.0;
    if (u >= 1.0)
        return 0.0;
    /* w = 1 - (3u^2 - 2u^3); dH/dd_m = p_m (ln p_m + H) / T */
    double dwdu = -6.0 * u * (1.0 - u), scale = dwdu / (e->ramp * ln_k * T);
    for (size_t m = 0; m < nk; m++)
        dwdd[m] = scale * pm[m] * (lp[m] + h);
    return 1.0 - u * u * (3.0 - 2.0 * u);
}

double sctx_path_weight(const sctx *c, const opt_entropy *e, size_t cut, mg_vec2 x, double *entropy,
                        size_t *kused)
{
    ent_cand cand[OPT_ENTROPY_KMAX];
    double dwdd[OPT_ENTROPY_KMAX], h = 0.0, w = 1.0;
    size_t nk = 0;
    if (entropy_on(e) && cut < c->p->ncuts)
        w = path_weight_eval(c, e, cut, x, cand, dwdd, &nk, &h);
    if (entropy)
        *entropy = h;
    if (kused)
        *kused = nk;
    return w;
}

/* Gradient only: grad += lambda * weight * coef * d f. */
static void scatter(sctx *c, double lambda, double coef, dn f, const long slotvar[MG_DN])
{
    if (!c->grad)
        return;
    double w = lambda * c->weight * coef;
    for (int k = 0; k < MG_DN; k++)
        if (slotvar[k] >= 0)
            c->grad[slotvar[k]] += w * f.d[k];
}

/* L_P at mill-path point x of cut i, whose wall point is xw: the mating mill path is the
 * cut that forms the nearest other part's surface at xw; none when that surface is a
 * fixed face (stock or another direction), which has no mill path to keep 2r away.
 * With 3+ parts the contribution is weighted by w(x) (entropy; slice_entropy.h). */
static void path_term(sctx *c, const opt_entropy *ent, size_t i, mg_vec2 xw, dn x, dn y, dn ds,
                      long slotvar[MG_DN])
{
    const mg_slice_problem *p = c->p;
    size_t a = p->cuts[i].part;
    double best = HUGE_VAL;
    pwit bpw = {0};
    for (size_t b = 0; b < p->nparts; b++) {
        if (b == a)
            continue;
        pwit w;
        double v = sctx_part_sdf(c, b, xw, &w);
        if (v < best) {
            best = v;
            bpw = w;
        }
    }
    if (best == HUGE_VAL || bpw.comp < 0)
        return;
    size_t bj = (size_t)bpw.comp;
    mg_vec2 xp = {x.v, y.v};
    owit bw;
    double v = oshape_sdf(&p->cuts[bj].path, xp, &bw);
    double tau = c->rad[i] + c->rad[bj] + c->o.clearance;
    if (!isfinite(v) || v - tau > c->rad[i] + c->rad[bj] + c->tol)
        return; /* no mating mill path across this wall */
    dseg S;
    sctx_dseg(c, &p->cuts[bj].path, (long)bj, bw.loop, bw.seg, 8, &S, slotvar);
    dn e = dn_addc(owit_sdf_dual(&bw, &S, x, y), -tau);
    dn f = dn_mul(ds, dn_mul(e, e));
    c->t.n_path++;
    if (!entropy_on(ent) || opposing_parts(c, a) < 2) {
        acc(c, &c->t.path, c->o.lambda_p, f, slotvar); /* exactly the unweighted term */
        return;
    }
    ent_cand cand[OPT_ENTROPY_KMAX];
    double dwdd[OPT_ENTROPY_KMAX], h;
    size_t nk;
    double w = path_weight_eval(c, ent, i, xp, cand, dwdd, &nk, &h);
    if (w == 1.0) {
        acc(c, &c->t.path, c->o.lambda_p, f, slotvar);
        return;
    }
    /* d(w f) = w df + f sum_m (dw/dd_m) dd_m; each d_m through its own witness segment */
    acc(c, &c->t.path, c->o.lambda_p, dn_scale(f, w), slotvar);
    if (!c->grad)
        return;
    for (size_t m = 0; m < nk; m++) {
        if (dwdd[m] == 0.0)
            continue;
        long sv[MG_DN];
        memcpy(sv, slotvar, sizeof sv);
        dseg Sm;
        size_t j = cand[m].cut;
        sctx_dseg(c, &p->cuts[j].path, (long)j, cand[m].w.loop, cand[m].w.seg, 8, &Sm, sv);
        dn dm = dn_scale(owit_sdf_dual(&cand[m].w, &Sm, x, y), cand[m].sg);
        scatter(c, c->o.lambda_p, f.v * dwdd[m], dm, sv);
    }
}

static size_t seg_count(double len, double spacing)
{
    double m = ceil(len / spacing);
    if (m < 1.0)
        m = 1.0;
    if (m > 20000.0)
        m = 20000.0;
    return (size_t)m;
}

/* Samples of cut i: its mill path (L_P) and its dilated contour (L_S). */
static void cut_terms(sctx *c, size_t i, unsigned terms, const opt_entropy *ent)
{
    const mg_slice_problem *p = c->p;
    const mg_shape *g = &p->cuts[i].path;
    size_t a = p->cuts[i].part;
    double r = c->rad[i];
    long slotvar[MG_DN];
    for (size_t l = 0; l < g->n; l++) {
        const mg_loop *lp = &g->loops[l];
        size_t n = lp->n;
        for (size_t s = 0; s < n; s++) {
            mg_vertex va = lp->v[s], vb = lp->v[(s + 1) % n];
            double len = pseg_length(va, vb);
            if (!(len > 1e-12) || !isfinite(len))
                continue;
            size_t m = seg_count(len, c->spacing);
            for (int k = 0; k < MG_DN; k++)
                slotvar[k] = -1;
            dseg S;
            sctx_dseg(c, g, (long)i, l, s, 0, &S, slotvar);
            /* constant weight: see docs/optimize.md (no length-shrinking bias) */
            dn ds = dn_c(c->spacing);
            for (size_t k = 0; k < m; k++) {
                double t = ((double)k + 0.5) / (double)m;
                mg_vec2 pp = pseg_point(va, vb, t), nn = pseg_normal(va, vb, t);
                mg_vec2 xw = {pp.x + r * nn.x, pp.y + r * nn.y};
                int kind = wall_point(c, i, xw);
                if (kind == 0 || (kind == 2 && !(terms & MG_TERM_FREE)) ||
                    (kind == 1 && !(terms & (MG_TERM_S | MG_TERM_P))))
                    continue;
                dn px, py, nx, ny;
                dseg_point(&S, t, &px, &py);
                if ((terms & (MG_TERM_S | MG_TERM_FREE))) {
                    dseg_normal(&S, t, &nx, &ny);
                    dn wx = dn_add(px, dn_scale(nx, r)), wy = dn_add(py, dn_scale(ny, r));
                    if (kind == 1 && (terms & MG_TERM_S))
                        surface_term(c, a, wx, wy, ds, slotvar);
                    else if (kind == 2)
                        free_term(c, a, wx, wy, ds, slotvar);
                }
                if (kind == 1 && (terms & MG_TERM_P))
                    path_term(c, ent, i, xw, px, py, ds, slotvar);
            }
        }
        if (!(terms & (MG_TERM_S | MG_TERM_FREE)) || r <= 0.0)
            continue;
        /* Corner arcs of radius r around convex vertices. Slots: prev (x, y, bulge) 0-2,
         * this vertex 3-5, next (x, y) 6-7. */
        long base = c->lbase[c->lfirst[i] + l];
        for (size_t s = 0; s < n; s++) {
            size_t ip = (s + n - 1) % n, inx = (s + 1) % n;
            mg_vertex vp = lp->v[ip], v = lp->v[s], vn = lp->v[inx];
            if (!(pseg_length(vp, v) > 1e-12) || !(pseg_length(v, vn) > 1e-12))
                continue;
            mg_vec2 n0 = pseg_normal(vp, v, 1.0), n1 = pseg_normal(v, vn, 0.0);
            double turn = atan2(n0.x * n1.y - n0.y * n1.x, n0.x * n1.x + n0.y * n1.y);
            if (!(turn > 1e-9))
                continue;
            size_t m = seg_count(r * turn, c->spacing);
            for (int k = 0; k < MG_DN; k++)
                slotvar[k] = -1;
            dn q[8];
            double qv[8] = {vp.x, vp.y, vp.bulge, v.x, v.y, v.bulge, vn.x, vn.y};
            long qi[8] = {3 * (long)ip, 3 * (long)ip + 1, 3 * (long)ip + 2, 3 * (long)s,
                          3 * (long)s + 1, 3 * (long)s + 2, 3 * (long)inx, 3 * (long)inx + 1};
            for (int k = 0; k < 8; k++) {
                if (base >= 0) {
                    q[k] = dn_var(qv[k], k);
                    slotvar[k] = base + qi[k];
                } else {
                    q[k] = dn_c(qv[k]);
                }
            }
            dseg Sp = {q[0], q[1], q[3], q[4], q[2]}, Sn = {q[3], q[4], q[6], q[7], q[5]};
            dn n0x, n0y, n1x, n1y;
            dseg_normal(&Sp, 1.0, &n0x, &n0y);
            dseg_normal(&Sn, 0.0, &n1x, &n1y);
            dn phi0 = dn_atan2(n0y, n0x);
            dn dturn = dn_atan2(dn_sub(dn_mul(n0x, n1y), dn_mul(n0y, n1x)),
                                dn_add(dn_mul(n0x, n1x), dn_mul(n0y, n1y)));
            dn ds = dn_c(c->spacing);
            for (size_t k = 0; k < m; k++) {
                double f = ((double)k + 0.5) / (double)m;
                double ph = phi0.v + f * turn;
                mg_vec2 xw = {v.x + r * cos(ph), v.y + r * sin(ph)};
                int kind = wall_point(c, i, xw);
                if (kind == 0 || (kind == 1 && !(terms & MG_TERM_S)) || (kind == 2 && !(terms & MG_TERM_FREE)))
                    continue;
                dn phk = dn_add(phi0, dn_scale(dturn, f));
                dn wx = dn_add(q[3], dn_scale(dn_cos(phk), r));
                dn wy = dn_add(q[4], dn_scale(dn_sin(phk), r));
                if (kind == 1)
                    surface_term(c, a, wx, wy, ds, slotvar);
                else
                    free_term(c, a, wx, wy, ds, slotvar);
            }
        }
    }
}

static void occ_terms(sctx *c)
{
    long slotvar[MG_DN];
    double h2 = c->cell * c->cell;
    for (size_t k = 0; k < c->nocc; k++) {
        const occ_pt *q = &c->occ[k];
        pwit w;
        double dv = sctx_part_sdf(c, q->part, q->x, &w);
        if (fabs(c->alpha * dv) > 60.0) {
            /* saturated sigmoid: derivative below 1e-26 */
            double e = (dv < 0.0 ? 1.0 : 0.0) - q->target;
            c->t.occ += h2 * e * e;
            c->t.n_occ++;
            continue;
        }
        for (int s = 0; s < MG_DN; s++)
            slotvar[s] = -1;
        dn d = sctx_part_sdf_dual(c, &w, dn_c(q->x.x), dn_c(q->x.y), slotvar);
        double z = -c->alpha * d.v;
        double sg = z >= 0.0 ? 1.0 / (1.0 + exp(-z)) : exp(z) / (1.0 + exp(z));
        dn o = dn_chain(d, sg, -c->alpha * sg * (1.0 - sg));
        dn e = dn_addc(o, -q->target);
        acc(c, &c->t.occ, c->o.lambda_occ, dn_scale(dn_mul(e, e), h2), slotvar);
        c->t.n_occ++;
    }
}

static void boundary_terms(sctx *c)
{
    const mg_slice_problem *p = c->p;
    long slotvar[MG_DN];
    for (size_t k = 0; k < c->nfb; k++) {
        const fb_pt *q = &c->fb[k];
        for (size_t i = 0; i < p->ncuts; i++) {
            if (p->cuts[i].part != q->part || p->cuts[i].path.n == 0)
                continue;
            owit w;
            double s = oshape_sdf(&p->cuts[i].path, q->y, &w);
            if (!(c->rad[i] - s > 0.0))
                continue;
            for (int z = 0; z < MG_DN; z++)
                slotvar[z] = -1;
            dseg S;
            sctx_dseg(c, &p->cuts[i].path, (long)i, w.loop, w.seg, 8, &S, slotvar);
            dn e = dn_sub(dn_c(c->rad[i]), owit_sdf_dual(&w, &S, dn_c(q->y.x), dn_c(q->y.y)));
            acc(c, &c->t.boundary, c->o.lambda_b, dn_scale(dn_mul(e, e), q->ds), slotvar);
            c->t.n_boundary++;
        }
    }
}

void sctx_eval(sctx *c, unsigned terms, double *grad)
{
    opt_entropy e;
    sctx_entropy_params(c, &e);
    sctx_eval_entropy(c, terms, grad, &e);
}

void sctx_eval_entropy(sctx *c, unsigned terms, double *grad, const opt_entropy *ent)
{
    memset(&c->t, 0, sizeof c->t);
    c->grad = grad;
    if (grad)
        memset(grad, 0, c->nvars * sizeof *grad);
    if (terms & (MG_TERM_S | MG_TERM_P | MG_TERM_FREE))
        for (size_t i = 0; i < c->p->ncuts; i++)
            cut_terms(c, i, terms, ent);
    if (terms & MG_TERM_OCC)
        occ_terms(c);
    if (terms & MG_TERM_B)
        boundary_terms(c);
    c->t.total = c->weight * ((terms & MG_TERM_S ? c->o.lambda_s * c->t.surface : 0.0) +
                              (terms & MG_TERM_P ? c->o.lambda_p * c->t.path : 0.0) +
                              (terms & MG_TERM_OCC ? c->o.lambda_occ * c->t.occ : 0.0) +
                              (terms & MG_TERM_B ? c->o.lambda_b * c->t.boundary : 0.0) +
                              (terms & MG_TERM_FREE ? c->o.lambda_free * c->t.free_wall : 0.0));
    c->grad = NULL;
}

mg_status mg_slice_loss(const mg_slice_problem *p, const mg_opt_options *o, const double *radii,
                        unsigned terms, mg_slice_terms *out, double *grad, mg_error *err)
{
    mg_opt_options def;
    if (!o) {
        mg_opt_options_default(&def);
        o = &def;
    }
    sctx c;
    mg_status st = sctx_init(&c, p, o, err);
    if (st != MG_OK)
        return st;
    if (radii)
        for (size_t i = 0; i < p->ncuts; i++)
            c.rad[i] = radii[i];
    sctx_eval(&c, terms, grad);
    if (out)
        *out = c.t;
    sctx_free(&c);
    return MG_OK;
}
