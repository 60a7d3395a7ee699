/* Exact part volume: exact planar sections integrated along an axis of the part's frame.
 *
 * The section area A(w) perpendicular to axis e is piecewise constant in w for prisms
 * parallel to e (their sections are their profiles, switched on and off at their floor
 * and top), and piecewise smooth for the others (their sections are strips or affine
 * images whose edges move with w). A(w) can only change its form at a floor or top of a
 * parallel prism, at the height of a vertex or of an arc's extreme point of another
 * prism, and where moving edges meet; the first two kinds are taken as breakpoints, the
 * rest is resolved by subdividing to 1/64 of the extent with 5 Gauss points each. */
#include "migumi/eval.h"
#include "migumi/vec.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct wlist {
    double *v;
    size_t n, cap;
    bool oom;
} wlist;

static void wl_add(wlist *l, double x)
{
    if (!isfinite(x) || l->oom)
        return;
    if (l->n == l->cap) {
        size_t c = l->cap ? 2 * l->cap : 64;
        double *nv = realloc(l->v, c * sizeof *nv);
        if (!nv) {
            l->oom = true;
            return;
        }
        l->v = nv;
        l->cap = c;
    }
    l->v[l->n++] = x;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static bool parallel(mg_vec3 n, mg_vec3 axis) { return fabs(mg_v3_dot(n, axis)) >= 1 - 1e-12; }

/* does the arc sweep through direction ang (radians) from its centre? */
static bool arc_passes(const mg_arc *a, double ang)
{
    double rel = fmod(a->sweep >= 0 ? ang - a->a0 : a->a0 - ang, 2 * MG_PI);
    if (rel < 0)
        rel += 2 * MG_PI;
    return rel <= fabs(a->sweep);
}

/* Heights along `axis` where the prism's section can change its form. */
static void prism_events(const mg_prism *pr, mg_vec3 axis, bool is_stock, wlist *w, double *lo, double *hi)
{
    const mg_frame *f = &pr->frame;
    double oA = mg_v3_dot(f->origin, axis), uA = mg_v3_dot(f->u, axis), vA = mg_v3_dot(f->v, axis);
    double nA = mg_v3_dot(f->n, axis);
    double zs[2] = {pr->zlo, pr->zhi};
    if (parallel(f->n, axis)) {
        for (int k = 0; k < 2; k++) {
            wl_add(w, oA + zs[k] * nA);
            if (is_stock && isfinite(zs[k])) {
                *lo = fmin(*lo, oA + zs[k] * nA);
                *hi = fmax(*hi, oA + zs[k] * nA);
            }
        }
        return;
    }
    for (size_t l = 0; l < pr->shape.n; l++) {
        const mg_loop *lp = &pr->shape.loops[l];
        for (size_t i = 0; i < lp->n; i++) {
            mg_vertex a = lp->v[i];
            double xy[3][2] = {{a.x, a.y}, {NAN, NAN}, {NAN, NAN}};
            mg_arc arc;
            if (a.bulge != 0 && mg_seg_arc(a, lp->v[(i + 1) % lp->n], &arc)) {
                double phi = atan2(vA, uA);
                for (int e = 0; e < 2; e++)
                    if (arc_passes(&arc, phi + e * MG_PI)) {
                        xy[1 + e][0] = arc.c.x + arc.r * cos(phi + e * MG_PI);
                        xy[1 + e][1] = arc.c.y + arc.r * sin(phi + e * MG_PI);
                    }
            }
            for (int q = 0; q < 3; q++)
                for (int k = 0; k < 2; k++) {
                    if (isnan(xy[q][0]) || !isfinite(zs[k]))
                        continue;
                    double h = oA + xy[q][0] * uA + xy[q][1] * vA + zs[k] * nA;
                    wl_add(w, h);
                    if (is_stock) {
                        *lo = fmin(*lo, h);
                        *hi = fmax(*hi, h);
                    }
                }
        }
    }
}

static const mg_vec3 AXES[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};

/* prisms parallel to the axis, cuts counted twice (a box stock is a prism along each of
 * its axes) */
static int parallel_count(const mg_eval_part *p, mg_vec3 a)
{
    int n = 0;
    for (size_t c = 0; c <= p->ncuts; c++) {
        const mg_prism *pr = c < p->ncuts ? &p->cuts[c] : &p->stock;
        bool box = c == p->ncuts && p->src->stock.kind == MG_STOCK_BOX &&
                   (parallel(a, AXES[0]) || parallel(a, AXES[1]) || parallel(a, AXES[2]));
        if (parallel(pr->frame.n, a) || box)
            n += c < p->ncuts ? 2 : 1;
    }
    return n;
}

/* the coordinate axis or cut normal most prisms are parallel to (coordinate axes win
 * ties) */
static mg_vec3 best_axis(const mg_eval_part *p)
{
    mg_vec3 best = AXES[2];
    int nb = parallel_count(p, best);
    for (size_t k = 0; k < 3 + p->ncuts; k++) {
        mg_vec3 a = k < 3 ? AXES[k] : p->cuts[k - 3].frame.n;
        int n = parallel_count(p, a);
        if (n > nb) {
            nb = n;
            best = a;
        }
    }
    return best;
}

/* The world plane of the section at height h along the axis of the part's frame. */
static mg_frame section_plane(const mg_eval_part *p, const mg_frame *axis, double h)
{
    mg_frame f = *axis;
    f.origin = mg_v3_scale(axis->n, h);
    return mg_frame_xform(&p->place, &f);
}

static const double GX5[5] = {-0.9061798459386640, -0.5384693101056831, 0, 0.5384693101056831,
                              0.9061798459386640};
static const double GW5[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                              0.4786286704993665, 0.2369268850561891};

/* The axis frame F (F.n the axis) and the intervals between breakpoints along it,
 * subdivided to at most maxstep where the section is not constant (maxstep <= 0: 1/64 of
 * the extent). */
static mg_status axis_intervals(const mg_eval_part *p, int axis, double maxstep, mg_frame *F, wlist *iv,
                                bool *constant, mg_error *err)
{
    memset(iv, 0, sizeof *iv);
    mg_vec3 A = axis >= 0 && axis <= 2 ? AXES[axis] : best_axis(p);
    int ax = axis >= 0 && axis <= 2 ? axis : 2;
    *F = (mg_frame){{0, 0, 0}, AXES[(ax + 1) % 3], AXES[(ax + 2) % 3], A};
    if (axis < 0 || axis > 2) {
        mg_status fs = mg_frame_from_normal((mg_vec3){0, 0, 0}, A, F, err);
        if (fs)
            return fs;
    }
    wlist w = {0};
    double lo = INFINITY, hi = -INFINITY;
    *constant = true;
    for (size_t c = 0; c <= p->ncuts; c++) {
        const mg_prism *pr = c < p->ncuts ? &p->cuts[c] : &p->stock;
        bool box_axis = c == p->ncuts && p->src->stock.kind == MG_STOCK_BOX &&
                        (parallel(A, AXES[0]) || parallel(A, AXES[1]) || parallel(A, AXES[2]));
        if (!parallel(pr->frame.n, A) && !box_axis)
            *constant = false;
        prism_events(pr, A, c == p->ncuts, &w, &lo, &hi);
    }
    if (w.oom) {
        free(w.v);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    qsort(w.v, w.n, sizeof *w.v, cmp_double);
    double tol = 1e-9 * (1 + fabs(lo) + fabs(hi));
    if (!(maxstep > 0))
        maxstep = (hi - lo) / 64;
    double prev = lo;
    for (size_t k = 0; k <= w.n && lo < hi; k++) {
        double x = k < w.n ? fmin(fmax(w.v[k], lo), hi) : hi;
        if (x - prev <= tol)
            continue;
        int sub = *constant ? 1 : (int)ceil((x - prev) / maxstep);
        for (int s = 0; s < sub; s++) {
            wl_add(iv, prev + (x - prev) * s / sub);
            wl_add(iv, prev + (x - prev) * (s + 1) / sub);
        }
        prev = x;
    }
    free(w.v);
    if (iv->oom) {
        free(iv->v);
        iv->v = NULL;
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    return MG_OK;
}

mg_status mg_eval_part_volume(const mg_eval_part *p, int axis, double *volume, mg_volume_info *info,
                              mg_error *err)
{
    *volume = 0;
    mg_frame F;
    wlist iv;
    bool constant;
    mg_status ist = axis_intervals(p, axis, 0, &F, &iv, &constant, err);
    if (ist)
        return ist;
    mg_vec3 A = F.n;
    int ng = constant ? 1 : 5;
    long ns = (long)(iv.n / 2) * ng;
    double *area = calloc(ns ? (size_t)ns : 1, sizeof *area), *wt = calloc(ns ? (size_t)ns : 1, sizeof *wt);
    mg_status *sts = calloc(ns ? (size_t)ns : 1, sizeof *sts);
    mg_error *errs = calloc(ns ? (size_t)ns : 1, sizeof *errs);
    if (!area || !wt || !sts || !errs) {
        free(area), free(wt), free(sts), free(errs), free(iv.v);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
#pragma omp parallel for schedule(dynamic, 1)
    for (long s = 0; s < ns; s++) {
        size_t k = (size_t)(s / ng);
        double a = iv.v[2 * k], b = iv.v[2 * k + 1], h;
        if (constant) {
            h = 0.5 * (a + b);
            wt[s] = b - a;
        } else {
            /* w = a + (b - a)(3u^2 - 2u^3): smooth through square-root ends (arcs) */
            double u = 0.5 * (1 + GX5[s % ng]);
            h = a + (b - a) * u * u * (3 - 2 * u);
            wt[s] = 0.5 * GW5[s % ng] * (b - a) * 6 * u * (1 - u);
        }
        mg_frame P = section_plane(p, &F, h);
        mg_shape S = {0};
        sts[s] = mg_eval_part_section(p, &P, 1e-4, &S, &errs[s]);
        area[s] = sts[s] == MG_OK ? mg_shape_area(&S) : 0;
        mg_shape_free(&S);
    }
    mg_status st = MG_OK;
    double vol = 0;
    for (long s = 0; s < ns; s++) {
        if (sts[s] != MG_OK && st == MG_OK) {
            st = sts[s];
            if (err)
                *err = errs[s];
        }
        vol += wt[s] * area[s];
    }
    free(area), free(wt), free(sts), free(errs), free(iv.v);
    if (st == MG_OK)
        *volume = vol;
    if (info)
        *info = (mg_volume_info){A, (size_t)ns, constant};
    return st;
}

/* ---------------------------------------------------------------- components */

/* The regions of a normalised shape: each outer (counter-clockwise) loop with the holes
 * whose smallest enclosing outer loop it is. */
static mg_status shape_regions(const mg_shape *s, mg_shape **out, size_t *nout, mg_error *err)
{
    size_t n = 0;
    for (size_t l = 0; l < s->n; l++)
        n += mg_loop_signed_area(&s->loops[l]) > 0;
    *nout = 0;
    *out = calloc(n ? n : 1, sizeof **out);
    if (!*out)
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    size_t *owner = calloc(s->n ? s->n : 1, sizeof *owner), *slot = calloc(s->n ? s->n : 1, sizeof *slot);
    mg_status st = owner && slot ? MG_OK : mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t l = 0; l < s->n && st == MG_OK; l++) {
        if (mg_loop_signed_area(&s->loops[l]) > 0) {
            slot[l] = (*nout)++;
            mg_shape one = {&s->loops[l], 1};
            st = mg_shape_copy(&(*out)[slot[l]], &one, err);
        }
    }
    for (size_t h = 0; h < s->n && st == MG_OK; h++) {
        if (mg_loop_signed_area(&s->loops[h]) >= 0 || s->loops[h].n == 0)
            continue;
        mg_vec2 q = {s->loops[h].v[0].x, s->loops[h].v[0].y};
        double best = INFINITY;
        owner[h] = SIZE_MAX;
        for (size_t o = 0; o < s->n; o++) {
            double A = mg_loop_signed_area(&s->loops[o]);
            mg_shape one = {&s->loops[o], 1};
            if (A > 0 && A < best && mg_shape_sdf(&one, q, NULL) <= 0) {
                best = A;
                owner[h] = o;
            }
        }
        if (owner[h] != SIZE_MAX)
            st = mg_shape_add_loop(&(*out)[slot[owner[h]]], &s->loops[h], err);
    }
    free(owner);
    free(slot);
    return st;
}

static size_t uf_root(size_t *par, size_t x)
{
    while (par[x] != x)
        x = par[x] = par[par[x]];
    return x;
}

mg_status mg_eval_part_components(const mg_eval_part *p, int axis, double pitch, size_t *count, mg_error *err)
{
    *count = 0;
    mg_frame F;
    wlist iv;
    bool constant;
    mg_status st = axis_intervals(p, axis, pitch, &F, &iv, &constant, err);
    if (st)
        return st;
    size_t nsec = iv.n / 2, total = 0, cap = 0;
    mg_shape **reg = calloc(nsec ? nsec : 1, sizeof *reg);
    size_t *nreg = calloc(nsec ? nsec : 1, sizeof *nreg), *first = calloc(nsec + 1, sizeof *first), *par = NULL;
    if (!reg || !nreg || !first)
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t k = 0; k < nsec && st == MG_OK; k++) {
        mg_frame P = section_plane(p, &F, 0.5 * (iv.v[2 * k] + iv.v[2 * k + 1]));
        mg_shape S = {0};
        st = mg_eval_part_section(p, &P, 0, &S, err);
        if (st == MG_OK)
            st = shape_regions(&S, &reg[k], &nreg[k], err);
        mg_shape_free(&S);
        first[k] = total;
        if (st == MG_OK && total + nreg[k] > cap) {
            cap = 2 * (total + nreg[k]) + 16;
            size_t *np = realloc(par, cap * sizeof *np);
            if (!np)
                st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
            else
                par = np;
        }
        for (size_t i = 0; i < nreg[k] && st == MG_OK; i++)
            par[total + i] = total + i;
        /* regions of neighbouring sections that overlap with positive area are one */
        for (size_t a = 0; k > 0 && a < nreg[k - 1] && st == MG_OK; a++)
            for (size_t b = 0; b < nreg[k] && st == MG_OK; b++) {
                mg_shape X = {0};
                st = mg_shape_boolean(&reg[k - 1][a], &reg[k][b], MG_BOOL_INTERSECTION, &X, err);
                if (st == MG_OK && mg_shape_area(&X) > 1e-9) {
                    size_t ra = uf_root(par, first[k - 1] + a), rb = uf_root(par, total + b);
                    par[ra > rb ? ra : rb] = ra > rb ? rb : ra;
                }
                mg_shape_free(&X);
            }
        total += nreg[k];
    }
    for (size_t k = 0; st == MG_OK && k < total; k++)
        *count += uf_root(par, k) == k;
    for (size_t k = 0; k < nsec && reg; k++) {
        for (size_t i = 0; i < nreg[k]; i++)
            mg_shape_free(&reg[k][i]);
        free(reg[k]);
    }
    free(reg), free(nreg), free(first), free(par), free(iv.v);
    return st;
}
