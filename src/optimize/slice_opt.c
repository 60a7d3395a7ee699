/* The slice optimiser: MO initialisation, AdamW with the radius schedule, topology
 * safeguards, iterate selection, and violation areas. */
#include "optimize/slice_ctx.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static bool same_topology(const mg_shape *a, const mg_shape *b)
{
    if (a->n != b->n)
        return false;
    size_t na = 0, nb = 0;
    for (size_t l = 0; l < a->n; l++) {
        na += a->loops[l].n;
        nb += b->loops[l].n;
    }
    return na == nb;
}

mg_status mg_slice_init_mo(mg_slice_problem *p, const mg_opt_options *o, mg_error *err)
{
    mg_opt_options def;
    if (!o) {
        mg_opt_options_default(&def);
        o = &def;
    }
    double f0 = o->r_start > 0.0 && o->r_start <= 1.0 ? o->r_start : 1.0;
    for (size_t i = 0; i < p->ncuts; i++) {
        mg_slice_cut *c = &p->cuts[i];
        if (c->frozen)
            continue;
        mg_shape g = {0};
        mg_status st = mg_shape_erode(&c->design, f0 * c->radius, &g, err);
        if (st != MG_OK)
            return st;
        c->start_radius = f0 * c->radius;
        if (f0 < 1.0) {
            mg_shape gf = {0};
            st = mg_shape_erode(&c->design, c->radius, &gf, err);
            if (st != MG_OK) {
                mg_shape_free(&g);
                return st;
            }
            if (!same_topology(&g, &gf)) {
                mg_shape_free(&g);
                g = gf;
                c->start_radius = c->radius;
            } else {
                mg_shape_free(&gf);
            }
        }
        mg_shape_free(&c->path);
        c->path = g;
    }
    return MG_OK;
}

/* ODF (opening + diff-flip, paper-notes §6 reading): Delta_i = f_i - open(f_i, r0) is the
 * material opening leaves in part a inside its cut; the part of it inside another part
 * b's design slice is added to the removal of b's cut nearest to it; then every path is
 * erode(f', r0). The targets f_i (designs) are not changed. */
mg_status mg_slice_init_odf(mg_slice_problem *p, const mg_opt_options *o, mg_error *err)
{
    mg_opt_options def;
    if (!o) {
        mg_opt_options_default(&def);
        o = &def;
    }
    double f0 = o->r_start > 0.0 && o->r_start <= 1.0 ? o->r_start : 1.0;
    size_t nc = p->ncuts, np = p->nparts;
    mg_shape *fx = calloc(nc + 1, sizeof *fx), *delta = calloc(nc + 1, sizeof *delta);
    mg_shape *dsl = calloc(np + 1, sizeof *dsl);
    mg_status st = MG_OK;
    if (!fx || !delta || !dsl) {
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        goto out;
    }
    for (size_t i = 0; i < nc && st == MG_OK; i++) {
        st = mg_shape_copy(&fx[i], &p->cuts[i].design, err);
        mg_shape op = {0};
        if (st == MG_OK)
            st = mg_shape_open(&p->cuts[i].design, f0 * p->cuts[i].radius, &op, err);
        if (st == MG_OK)
            st = mg_shape_boolean(&p->cuts[i].design, &op, MG_BOOL_DIFFERENCE, &delta[i], err);
        mg_shape_free(&op);
    }
    for (size_t b = 0; b < np && st == MG_OK; b++) {
        st = mg_shape_copy(&dsl[b], &p->parts[b].fixed, err);
        for (size_t j = 0; j < nc && st == MG_OK; j++) {
            if (p->cuts[j].part != b)
                continue;
            mg_shape t = {0};
            st = mg_shape_boolean(&dsl[b], &p->cuts[j].design, MG_BOOL_DIFFERENCE, &t, err);
            mg_shape_free(&dsl[b]);
            dsl[b] = t;
        }
    }
    for (size_t i = 0; i < nc && st == MG_OK; i++) {
        if (delta[i].n == 0)
            continue;
        for (size_t b = 0; b < np && st == MG_OK; b++) {
            if (b == p->cuts[i].part)
                continue;
            mg_shape e = {0};
            st = mg_shape_boolean(&delta[i], &dsl[b], MG_BOOL_INTERSECTION, &e, err);
            if (st != MG_OK || e.n == 0 || !(mg_shape_area(&e) > 1e-9)) {
                mg_shape_free(&e);
                continue;
            }
            /* the cut of b whose design is nearest to the flipped region */
            mg_vec2 q = {e.loops[0].v[0].x, e.loops[0].v[0].y};
            size_t bj = nc;
            double bd = HUGE_VAL;
            for (size_t j = 0; j < nc; j++) {
                if (p->cuts[j].part != b || p->cuts[j].frozen)
                    continue;
                double d = fabs(oshape_sdf(&p->cuts[j].design, q, NULL));
                if (d < bd) {
                    bd = d;
                    bj = j;
                }
            }
            if (bj < nc) {
                mg_shape u = {0};
                st = mg_shape_boolean(&fx[bj], &e, MG_BOOL_UNION, &u, err);
                if (st == MG_OK) {
                    mg_shape_free(&fx[bj]);
                    fx[bj] = u;
                }
            }
            mg_shape_free(&e);
        }
    }
    for (size_t i = 0; i < nc && st == MG_OK; i++) {
        if (p->cuts[i].frozen)
            continue;
        mg_shape g = {0};
        st = mg_shape_erode(&fx[i], f0 * p->cuts[i].radius, &g, err);
        if (st == MG_OK && f0 < 1.0) {
            mg_shape gf = {0};
            st = mg_shape_erode(&fx[i], p->cuts[i].radius, &gf, err);
            if (st == MG_OK && !same_topology(&g, &gf)) {
                mg_shape_free(&g);
                g = gf;
                gf = (mg_shape){0};
                p->cuts[i].start_radius = p->cuts[i].radius;
            } else {
                p->cuts[i].start_radius = f0 * p->cuts[i].radius;
            }
            mg_shape_free(&gf);
        } else {
            p->cuts[i].start_radius = p->cuts[i].radius;
        }
        if (st == MG_OK) {
            mg_shape_free(&p->cuts[i].path);
            p->cuts[i].path = g;
        } else {
            mg_shape_free(&g);
        }
    }
out:
    for (size_t i = 0; fx && i < nc; i++)
        mg_shape_free(&fx[i]);
    for (size_t i = 0; delta && i < nc; i++)
        mg_shape_free(&delta[i]);
    for (size_t b = 0; dsl && b < np; b++)
        mg_shape_free(&dsl[b]);
    free(fx);
    free(delta);
    free(dsl);
    return st;
}

/* ------------------------------------------------------------ safeguards ---- */

typedef struct piece {
    double x0, y0, x1, y1;
    size_t loop, idx; /* position in its loop's piece sequence */
} piece;

static int orient(double ax, double ay, double bx, double by, double cx, double cy)
{
    double v = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
    double s = fabs(bx - ax) + fabs(by - ay) + fabs(cx - ax) + fabs(cy - ay);
    if (fabs(v) <= 1e-14 * s * s)
        return 0;
    return v > 0 ? 1 : -1;
}

static bool on_seg(double ax, double ay, double bx, double by, double px, double py)
{
    return fmin(ax, bx) <= px && px <= fmax(ax, bx) && fmin(ay, by) <= py && py <= fmax(ay, by);
}

static bool pieces_cross(const piece *a, const piece *b)
{
    int o1 = orient(a->x0, a->y0, a->x1, a->y1, b->x0, b->y0);
    int o2 = orient(a->x0, a->y0, a->x1, a->y1, b->x1, b->y1);
    int o3 = orient(b->x0, b->y0, b->x1, b->y1, a->x0, a->y0);
    int o4 = orient(b->x0, b->y0, b->x1, b->y1, a->x1, a->y1);
    if (o1 != o2 && o3 != o4 && o1 && o2 && o3 && o4)
        return true;
    if (o1 == 0 && on_seg(a->x0, a->y0, a->x1, a->y1, b->x0, b->y0))
        return true;
    if (o2 == 0 && on_seg(a->x0, a->y0, a->x1, a->y1, b->x1, b->y1))
        return true;
    if (o3 == 0 && on_seg(b->x0, b->y0, b->x1, b->y1, a->x0, a->y0))
        return true;
    if (o4 == 0 && on_seg(b->x0, b->y0, b->x1, b->y1, a->x1, a->y1))
        return true;
    return false;
}

static bool shape_valid(const mg_shape *s, double min_len)
{
    size_t np = 0;
    for (size_t l = 0; l < s->n; l++) {
        const mg_loop *lp = &s->loops[l];
        if (lp->n < 2)
            return false;
        for (size_t i = 0; i < lp->n; i++) {
            mg_vertex a = lp->v[i], b = lp->v[(i + 1) % lp->n];
            if (!isfinite(a.x) || !isfinite(a.y) || !isfinite(a.bulge) || fabs(a.bulge) > 4.0)
                return false;
            double len = pseg_length(a, b);
            if (!(len >= min_len) || !isfinite(len))
                return false;
            np += a.bulge == 0.0 ? 1 : (size_t)fmax(2.0, ceil(fabs(4.0 * atan(a.bulge)) / (MG_PI / 16.0)));
        }
        if (!(fabs(oloop_area(lp)) > min_len * min_len))
            return false;
    }
    piece *pc = malloc((np + 1) * sizeof *pc);
    if (!pc)
        return false;
    size_t k = 0;
    size_t *first = calloc(s->n + 1, sizeof *first);
    if (!first) {
        free(pc);
        return false;
    }
    for (size_t l = 0; l < s->n; l++) {
        const mg_loop *lp = &s->loops[l];
        first[l] = k;
        size_t idx = 0;
        for (size_t i = 0; i < lp->n; i++) {
            mg_vertex a = lp->v[i], b = lp->v[(i + 1) % lp->n];
            size_t m = a.bulge == 0.0 ? 1 : (size_t)fmax(2.0, ceil(fabs(4.0 * atan(a.bulge)) / (MG_PI / 16.0)));
            mg_vec2 q0 = {a.x, a.y};
            for (size_t j = 1; j <= m; j++) {
                mg_vec2 q1 = j == m ? (mg_vec2){b.x, b.y} : pseg_point(a, b, (double)j / (double)m);
                pc[k].x0 = q0.x;
                pc[k].y0 = q0.y;
                pc[k].x1 = q1.x;
                pc[k].y1 = q1.y;
                pc[k].loop = l;
                pc[k].idx = idx++;
                k++;
                q0 = q1;
            }
        }
    }
    first[s->n] = k;
    bool ok = true;
    for (size_t i = 0; i < k && ok; i++)
        for (size_t j = i + 1; j < k && ok; j++) {
            if (pc[i].loop == pc[j].loop) {
                size_t cnt = first[pc[i].loop + 1] - first[pc[i].loop];
                size_t di = pc[i].idx, dj = pc[j].idx;
                if (dj == di + 1 || (di == 0 && dj == cnt - 1))
                    continue;
            }
            if (pieces_cross(&pc[i], &pc[j]))
                ok = false;
        }
    free(first);
    free(pc);
    return ok;
}

bool mg_slice_paths_valid(const mg_slice_problem *p, double min_len)
{
    for (size_t i = 0; i < p->ncuts; i++)
        if (!p->cuts[i].frozen && !shape_valid(&p->cuts[i].path, min_len))
            return false;
    return true;
}

/* Loop orientations must not flip either. */
static bool orientations_kept(const mg_slice_problem *p, const double *sign0)
{
    size_t k = 0;
    for (size_t i = 0; i < p->ncuts; i++)
        for (size_t l = 0; l < p->cuts[i].path.n; l++, k++)
            if (!p->cuts[i].frozen && oloop_area(&p->cuts[i].path.loops[l]) * sign0[k] <= 0.0)
                return false;
    return true;
}

/* ------------------------------------------------------------- optimiser ---- */

static double sched_frac(const mg_opt_options *o, int it)
{
    double f0 = o->r_start > 0.0 && o->r_start <= 1.0 ? o->r_start : 1.0;
    double ramp_it = o->ramp * (double)o->iterations;
    if (!(ramp_it >= 1.0) || (double)it >= ramp_it)
        return 1.0;
    return f0 + (1.0 - f0) * (double)it / ramp_it;
}

static double lr_at(const mg_opt_options *o, int it)
{
    double ramp_it = o->ramp * (double)o->iterations;
    if ((double)it < ramp_it)
        return o->lr;
    double hold = (double)o->iterations - ramp_it;
    double f = hold > 0.0 ? ((double)it - ramp_it) / hold : 1.0;
    if (f > 1.0)
        f = 1.0;
    double lo = o->lr_final > 0.0 ? o->lr_final : 1.0;
    return o->lr * (lo + (1.0 - lo) * 0.5 * (1.0 + cos(MG_PI * f)));
}

static bool better(const mg_slice_terms *a, const mg_slice_terms *b)
{
    double tol = 1e-12 + 1e-9 * fabs(b->boundary);
    if (a->boundary < b->boundary - tol)
        return true;
    if (a->boundary > b->boundary + tol)
        return false;
    return a->total < b->total;
}

mg_status mg_slice_optimize(mg_slice_problem *p, const mg_opt_options *o, mg_opt_report *rep,
                            mg_error *err)
{
    mg_opt_options def;
    if (!o) {
        mg_opt_options_default(&def);
        o = &def;
    }
    if (o->iterations < 0 || !(o->lr >= 0.0) || !isfinite(o->lr))
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "invalid optimiser options");
    mg_opt_report R;
    memset(&R, 0, sizeof R);
    sctx c;
    mg_status st = sctx_init(&c, p, o, err);
    if (st != MG_OK)
        return st;
    size_t n = c.nvars, nl = 0;
    for (size_t i = 0; i < p->ncuts; i++)
        nl += p->cuts[i].path.n;
    double *x = calloc(n + 1, sizeof *x), *x0 = calloc(n + 1, sizeof *x0), *g = calloc(n + 1, sizeof *g);
    double *m1 = calloc(n + 1, sizeof *m1), *m2 = calloc(n + 1, sizeof *m2), *step = calloc(n + 1, sizeof *step);
    double *best = calloc(n + 1, sizeof *best), *trial = calloc(n + 1, sizeof *trial);
    double *sign0 = calloc(nl + 1, sizeof *sign0);
    bool *isbulge = calloc(n + 1, sizeof *isbulge);
    if (!x || !x0 || !g || !m1 || !m2 || !step || !best || !trial || !sign0 || !isbulge) {
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        goto done;
    }
    mg_slice_get_vars(p, x);
    memcpy(x0, x, n * sizeof *x);
    memcpy(best, x, n * sizeof *x);
    for (size_t k = 2; k < n; k += 3)
        isbulge[k] = true;
    {
        size_t k = 0;
        for (size_t i = 0; i < p->ncuts; i++)
            for (size_t l = 0; l < p->cuts[i].path.n; l++)
                sign0[k++] = oloop_area(&p->cuts[i].path.loops[l]) >= 0.0 ? 1.0 : -1.0;
    }
    double min_len = 1e-4 * c.rmax;
    sctx_eval(&c, MG_TERM_ALL, NULL);
    R.initial = c.t;
    mg_slice_terms best_t;
    bool have_best = false;
    double lr_b = o->unit_mm > 0.0 ? 1.0 / o->unit_mm : 1.0;
    int T = o->iterations;
    for (int it = 0; it <= T; it++) {
        double fr = sched_frac(o, it);
        for (size_t i = 0; i < p->ncuts; i++) {
            double r1 = p->cuts[i].radius, r0 = p->cuts[i].start_radius;
            double f0 = o->r_start > 0.0 && o->r_start <= 1.0 ? o->r_start : 1.0;
            if (r0 > 0.0 && r0 < r1 && f0 < 1.0) {
                /* ramp from r0 to r1 on the schedule's clock */
                double u = (fr - f0) / (1.0 - f0);
                c.rad[i] = r0 + (r1 - r0) * u;
            } else {
                c.rad[i] = r1;
            }
        }
        sctx_eval(&c, MG_TERM_ALL, it < T ? g : NULL);
        if (!isfinite(c.t.total)) {
            /* numerical trouble: stop here with the best iterate so far */
            break;
        }
        if (fr == 1.0 && (!have_best || better(&c.t, &best_t))) {
            best_t = c.t;
            memcpy(best, x, n * sizeof *x);
            R.best_iter = it;
            have_best = true;
        }
        if (o->progress)
            o->progress(o->progress_user, "optimise", it, T, c.t.total);
        if (it == T)
            break;
        double lr = lr_at(o, it);
        double b1 = o->beta1, b2 = o->beta2;
        double c1 = 1.0 - pow(b1, it + 1), c2 = 1.0 - pow(b2, it + 1);
        for (size_t k = 0; k < n; k++) {
            double gk = isfinite(g[k]) ? g[k] : 0.0;
            m1[k] = b1 * m1[k] + (1.0 - b1) * gk;
            m2[k] = b2 * m2[k] + (1.0 - b2) * gk * gk;
            double lk = isbulge[k] ? lr * lr_b : lr;
            step[k] = lk * ((m1[k] / c1) / (sqrt(m2[k] / c2) + o->adam_eps) + o->weight_decay * (x[k] - x0[k]));
        }
        double scale = 1.0;
        bool accepted = false;
        for (int h = 0; h <= o->max_halvings; h++) {
            for (size_t k = 0; k < n; k++)
                trial[k] = x[k] - scale * step[k];
            mg_slice_set_vars(p, trial);
            if (mg_slice_paths_valid(p, min_len) && orientations_kept(p, sign0)) {
                accepted = true;
                break;
            }
            scale *= 0.5;
            R.halvings++;
        }
        if (accepted) {
            memcpy(x, trial, n * sizeof *x);
        } else {
            mg_slice_set_vars(p, x);
            R.rejected_steps++;
        }
        R.iterations = it + 1;
    }
    mg_slice_set_vars(p, best);
    for (size_t i = 0; i < p->ncuts; i++)
        c.rad[i] = p->cuts[i].radius;
    sctx_eval(&c, MG_TERM_ALL, NULL);
    R.final = c.t;
    if (rep)
        *rep = R;
done:
    free(x);
    free(x0);
    free(g);
    free(m1);
    free(m2);
    free(step);
    free(best);
    free(trial);
    free(sign0);
    free(isbulge);
    sctx_free(&c);
    return st;
}

/* ------------------------------------------------------------- violation ---- */

mg_status mg_slice_violation(const mg_slice_problem *p, double cell, double *overlap, double *gap,
                             mg_error *err)
{
    *overlap = 0.0;
    *gap = 0.0;
    if (!(cell > 0.0) || !isfinite(cell))
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "violation cell must be positive");
    mg_opt_options o;
    mg_opt_options_default(&o);
    o.grid = 1e9; /* no occupancy grid needed */
    sctx c;
    mg_status st = sctx_init(&c, p, &o, err);
    if (st != MG_OK)
        return st;
    mg_bbox2 bb = {HUGE_VAL, HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    for (size_t a = 0; a < p->nparts; a++) {
        mg_bbox2 b = mg_shape_bbox(&p->parts[a].fixed);
        bb.minx = fmin(bb.minx, b.minx);
        bb.miny = fmin(bb.miny, b.miny);
        bb.maxx = fmax(bb.maxx, b.maxx);
        bb.maxy = fmax(bb.maxy, b.maxy);
    }
    if (!(bb.maxx > bb.minx) || !(bb.maxy > bb.miny)) {
        sctx_free(&c);
        return MG_OK;
    }
    long nx = (long)ceil((bb.maxx - bb.minx) / cell), ny = (long)ceil((bb.maxy - bb.miny) / cell);
    if ((double)nx * (double)ny > 1e8) {
        sctx_free(&c);
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "violation cell %g mm is too small", cell);
    }
    double ov = 0.0, gp = 0.0, a2 = cell * cell;
    for (long iy = 0; iy < ny; iy++) {
        double rov = 0.0, rgp = 0.0;
        for (long ix = 0; ix < nx; ix++) {
            mg_vec2 x = {bb.minx + ((double)ix + 0.5) * cell, bb.miny + ((double)iy + 0.5) * cell};
            int cnt = 0;
            bool design = false;
            for (size_t a = 0; a < p->nparts; a++) {
                /* quick reject: outside the fixed region */
                if (sctx_part_sdf(&c, a, x, NULL) < 0.0)
                    cnt++;
                if (!design && sctx_design_sdf(&c, a, x) < 0.0)
                    design = true;
            }
            if (cnt >= 2)
                rov += a2;
            else if (cnt == 0 && design)
                rgp += a2;
        }
        ov += rov;
        gp += rgp;
    }
    *overlap = ov;
    *gap = gp;
    sctx_free(&c);
    return MG_OK;
}
