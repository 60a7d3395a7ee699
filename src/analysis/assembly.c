/* Assemblability of a joint design: every part follows its path through the assembly
 * states in small steps and no two parts may overlap on the way; at the last state the
 * parts are apart. Definitions: include/migumi/dataset.h. */
#include "an_internal.h"
#include "coupling.h"
#include "migumi/analysis.h"
#include "rows.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* row positions inside their cells, different for the two row axes: off the round
 * coordinates of faces and off diagonal planes such as a mitre z = y */
#define ROW_PHASE_U 0.5173
#define ROW_PHASE_V 0.6389

typedef struct row_scratch {
    mg_ivals a, b;
    mg_eval_scratch sc;
} row_scratch;

static void scratch_free(row_scratch *s)
{
    mg_ivals_free(&s->a);
    mg_ivals_free(&s->b);
    mg_eval_scratch_free(&s->sc);
}

/* intervals of the world line p0 + t d (t in [0, len]) inside part p at its placement */
static mg_status part_row(const mg_eval_part *p, mg_vec3 p0, mg_vec3 d, double len, mg_ivals *out,
                          row_scratch *s, mg_error *err)
{
    mg_vec3 q = mg_xform_apply(&p->inv, p0);
    mg_vec3 dl = mg_xform_rotate(&p->inv, d);
    return mg_eval_part_line_local(p, q, dl, 0, len, out, &s->sc, err);
}

/* Row (i, k) of r through parts a and b, into s->a and s->b; s->b is not computed
 * (and stale) when a's row is empty. */
static mg_status pair_row(const mg_eval_part *pa, const mg_eval_part *pb, const an_rows *r, long i,
                          long k, row_scratch *s, mg_error *err)
{
    mg_vec3 p0 = an_rows_start(r, (double)i + ROW_PHASE_U, (double)k + ROW_PHASE_V);
    mg_status st = part_row(pa, p0, r->d, r->len, &s->a, s, err);
    if (st || s->a.n == 0)
        return st;
    return part_row(pb, p0, r->d, r->len, &s->b, s, err);
}

/* smallest distance between an interval of a and one of b (0 when they touch/overlap) */
static double ivals_distance(const mg_ivals *a, const mg_ivals *b)
{
    double best = INFINITY;
    for (size_t i = 0; i < a->n; i++)
        for (size_t k = 0; k < b->n; k++) {
            double g = fmax(a->t[2 * i], b->t[2 * k]) - fmin(a->t[2 * i + 1], b->t[2 * k + 1]);
            if (g < best)
                best = g;
        }
    return best < 0 ? 0 : best;
}

/* world bounding box of a placed part's stock box */
static void placed_bbox(const mg_eval_part *p, mg_vec3 *lo, mg_vec3 *hi)
{
    *lo = (mg_vec3){INFINITY, INFINITY, INFINITY};
    *hi = (mg_vec3){-INFINITY, -INFINITY, -INFINITY};
    for (int c = 0; c < 8; c++) {
        mg_vec3 q = {(c & 1) ? p->hi.x : p->lo.x, (c & 2) ? p->hi.y : p->lo.y,
                     (c & 4) ? p->hi.z : p->lo.z};
        mg_vec3 w = mg_xform_apply(&p->place, q);
        for (int k = 0; k < 3; k++) {
            mg_v3_set(lo, k, fmin(mg_v3_get(*lo, k), mg_v3_get(w, k)));
            mg_v3_set(hi, k, fmax(mg_v3_get(*hi, k), mg_v3_get(w, k)));
        }
    }
}

/* Overlap volume of parts a and b at their current placements, by rows of spacing cell
 * along axis `axis` (0..2; -1: the longest side of their boxes' intersection). The
 * caller passes the axis of the pair's relative motion: an overlap that motion creates
 * grows along it, and rows along it measure its depth exactly even while it is thinner
 * than the row spacing. */
static mg_status pair_overlap(const mg_eval_part *pa, const mg_eval_part *pb, double cell, int axis,
                              double *vol, row_scratch *s, mg_error *err)
{
    *vol = 0;
    mg_vec3 alo, ahi, blo, bhi;
    placed_bbox(pa, &alo, &ahi);
    placed_bbox(pb, &blo, &bhi);
    mg_vec3 lo, hi;
    int ax = 0;
    double best = -1;
    for (int k = 0; k < 3; k++) {
        double l = fmax(mg_v3_get(alo, k), mg_v3_get(blo, k)), h = fmin(mg_v3_get(ahi, k), mg_v3_get(bhi, k));
        if (!(h - l > 1e-9))
            return MG_OK;
        mg_v3_set(&lo, k, l);
        mg_v3_set(&hi, k, h);
        if (h - l > best) {
            best = h - l;
            ax = k;
        }
    }
    if (axis >= 0 && axis < 3)
        ax = axis;
    an_rows r;
    an_rows_init(&r, lo, hi, ax, cell);
    double sum = 0;
    for (long i = 0; i < r.nu; i++)
        for (long k = 0; k < r.nv; k++) {
            mg_status st = pair_row(pa, pb, &r, i, k, s, err);
            if (st)
                return st;
            if (s->a.n == 0)
                continue;
            sum += an_ivals_overlap(&s->a, &s->b);
        }
    *vol = sum * r.hu * r.hv;
    return MG_OK;
}

/* Smallest distance along grid rows (three directions, spacing cell) between parts a and
 * b inside their boxes' intersection grown by `grow`; INFINITY when no row sees both. */
static mg_status pair_row_distance(const mg_eval_part *pa, const mg_eval_part *pb, double cell,
                                   double grow, double *dist, row_scratch *s, mg_error *err)
{
    *dist = INFINITY;
    mg_vec3 alo, ahi, blo, bhi, lo, hi;
    placed_bbox(pa, &alo, &ahi);
    placed_bbox(pb, &blo, &bhi);
    for (int k = 0; k < 3; k++) {
        double l = fmax(mg_v3_get(alo, k), mg_v3_get(blo, k)) - grow;
        double h = fmin(mg_v3_get(ahi, k), mg_v3_get(bhi, k)) + grow;
        if (!(h > l))
            return MG_OK;
        mg_v3_set(&lo, k, l);
        mg_v3_set(&hi, k, h);
    }
    for (int ax = 0; ax < 3; ax++) {
        an_rows r;
        an_rows_init(&r, lo, hi, ax, cell);
        for (long i = 0; i < r.nu; i++)
            for (long k = 0; k < r.nv; k++) {
                mg_status st = pair_row(pa, pb, &r, i, k, s, err);
                if (st)
                    return st;
                if (s->a.n == 0 || s->b.n == 0)
                    continue;
                double g = ivals_distance(&s->a, &s->b);
                if (g < *dist)
                    *dist = g;
            }
    }
    return MG_OK;
}

/* ---- rotation interpolation (geodesic) ---- */

static void mat_mul(const double a[3][3], const double b[3][3], double out[3][3])
{
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            out[i][k] = a[i][0] * b[0][k] + a[i][1] * b[1][k] + a[i][2] * b[2][k];
}

/* axis-angle of a rotation matrix: angle in [0, pi], unit axis */
static double rot_log(const double R[3][3], mg_vec3 *axis)
{
    double c = 0.5 * (R[0][0] + R[1][1] + R[2][2] - 1);
    c = fmax(-1, fmin(1, c));
    double ang = acos(c);
    mg_vec3 w = {R[2][1] - R[1][2], R[0][2] - R[2][0], R[1][0] - R[0][1]};
    double wl = sqrt(mg_v3_dot(w, w));
    if (ang < 1e-12) {
        *axis = (mg_vec3){1, 0, 0};
        return 0;
    }
    if (wl > 1e-9) {
        *axis = mg_v3_scale(w, 1 / wl);
        return ang;
    }
    /* angle near pi: axis from the diagonal of (R + I) / 2 = a a^T */
    double xx = fmax(0, 0.5 * (R[0][0] + 1)), yy = fmax(0, 0.5 * (R[1][1] + 1)),
           zz = fmax(0, 0.5 * (R[2][2] + 1));
    mg_vec3 a;
    if (xx >= yy && xx >= zz) {
        double x = sqrt(xx);
        a = (mg_vec3){x, 0.5 * (R[0][1] + R[1][0]) / (2 * x), 0.5 * (R[0][2] + R[2][0]) / (2 * x)};
    } else if (yy >= zz) {
        double y = sqrt(yy);
        a = (mg_vec3){0.5 * (R[0][1] + R[1][0]) / (2 * y), y, 0.5 * (R[1][2] + R[2][1]) / (2 * y)};
    } else {
        double z = sqrt(zz);
        a = (mg_vec3){0.5 * (R[0][2] + R[2][0]) / (2 * z), 0.5 * (R[1][2] + R[2][1]) / (2 * z), z};
    }
    double al = sqrt(mg_v3_dot(a, a));
    *axis = al > 0 ? mg_v3_scale(a, 1 / al) : (mg_vec3){1, 0, 0};
    return ang;
}

static void rot_exp(mg_vec3 a, double ang, double R[3][3])
{
    double c = cos(ang), s = sin(ang), C = 1 - c;
    R[0][0] = c + a.x * a.x * C;
    R[0][1] = a.x * a.y * C - a.z * s;
    R[0][2] = a.x * a.z * C + a.y * s;
    R[1][0] = a.y * a.x * C + a.z * s;
    R[1][1] = c + a.y * a.y * C;
    R[1][2] = a.y * a.z * C - a.x * s;
    R[2][0] = a.z * a.x * C - a.y * s;
    R[2][1] = a.z * a.y * C + a.x * s;
    R[2][2] = c + a.z * a.z * C;
}

typedef struct seg_interp {
    mg_xform xa, xb;
    mg_vec3 axis;
    double angle;
} seg_interp;

static void interp_init(seg_interp *si, const mg_xform *xa, const mg_xform *xb)
{
    si->xa = *xa;
    si->xb = *xb;
    double at[3][3], rel[3][3];
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            at[i][k] = xa->rot[k][i];
    mat_mul(at, xb->rot, rel); /* Ra^T Rb */
    si->angle = rot_log(rel, &si->axis);
}

static mg_xform interp_at(const seg_interp *si, double t)
{
    mg_xform x;
    if (si->angle == 0) {
        memcpy(x.rot, si->xa.rot, sizeof x.rot);
    } else {
        double e[3][3];
        rot_exp(si->axis, t * si->angle, e);
        mat_mul(si->xa.rot, e, x.rot);
    }
    x.t = mg_v3_add(mg_v3_scale(si->xa.t, 1 - t), mg_v3_scale(si->xb.t, t));
    return x;
}

static void set_place(mg_eval_part *p, const mg_xform *x)
{
    p->place = *x;
    p->inv = mg_xform_inverse(x);
}

/* corner displacement bound over a segment */
static double seg_travel(const mg_eval_part *p, const seg_interp *si)
{
    double best = 0;
    for (int c = 0; c < 8; c++) {
        mg_vec3 q = {(c & 1) ? p->hi.x : p->lo.x, (c & 2) ? p->hi.y : p->lo.y,
                     (c & 4) ? p->hi.z : p->lo.z};
        mg_vec3 wa = mg_xform_apply(&si->xa, q), wb = mg_xform_apply(&si->xb, q);
        mg_vec3 dd = mg_v3_sub(wb, wa);
        double chord = sqrt(mg_v3_dot(dd, dd));
        double arc = si->angle * sqrt(mg_v3_dot(q, q));
        double m = chord + arc;
        if (m > best)
            best = m;
    }
    return best;
}

/* Overlap of every pair at the current placements; the first pair over tol (or the
 * largest) is reported. */
static mg_status config_overlap(const mg_eval *a, const seg_interp *si, double cell, double tol,
                                double *maxov, size_t *ia, size_t *ib, bool *hit, row_scratch *s,
                                mg_error *err)
{
    *maxov = 0;
    *hit = false;
    for (size_t i = 0; i < a->nparts; i++)
        for (size_t k = i + 1; k < a->nparts; k++) {
            /* rows along the dominant axis of the pair's relative translation */
            mg_vec3 rel = mg_v3_sub(mg_v3_sub(si[i].xb.t, si[i].xa.t), mg_v3_sub(si[k].xb.t, si[k].xa.t));
            int axis = -1;
            double best = 1e-12;
            for (int q = 0; q < 3; q++)
                if (fabs(mg_v3_get(rel, q)) > best) {
                    best = fabs(mg_v3_get(rel, q));
                    axis = q;
                }
            double v;
            mg_status st = pair_overlap(&a->parts[i], &a->parts[k], cell, axis, &v, s, err);
            if (st)
                return st;
            if (v > *maxov && !*hit) {
                *maxov = v;
                *ia = i;
                *ib = k;
            }
            if (v > tol && !*hit) {
                *hit = true;
                *maxov = v;
                *ia = i;
                *ib = k;
            }
        }
    return MG_OK;
}

/* Exact overlap of every pair at the current placements, slice-wise (2D booleans on
 * sections, Gauss-Legendre between breakpoints: the integration of `migumi check`), over
 * the union along the slice axis of the pairs' box intersections. The rows of
 * pair_overlap sample the cross-section of an overlap at `cell`: a sliver thinner than
 * that running along the rows (a pin whose edges sit in the fillets of its hole) falls
 * between them. The first pair over tol (or the largest) is reported. */
static mg_status state_overlap(const mg_eval *a, double tol, double *maxov, size_t *ia, size_t *ib,
                               bool *hit, mg_error *err)
{
    *maxov = 0;
    *hit = false;
    const size_t np = a->nparts, npairs = np * (np - (np > 0)) / 2;
    int A = an_choose_axis(a);
    double wlo = INFINITY, whi = -INFINITY;
    for (size_t i = 0; i < np; i++)
        for (size_t k = i + 1; k < np; k++) {
            mg_vec3 alo, ahi, blo, bhi;
            placed_bbox(&a->parts[i], &alo, &ahi);
            placed_bbox(&a->parts[k], &blo, &bhi);
            bool meet = true;
            for (int q = 0; q < 3; q++)
                meet = meet && fmin(mg_v3_get(ahi, q), mg_v3_get(bhi, q)) -
                                       fmax(mg_v3_get(alo, q), mg_v3_get(blo, q)) > 1e-9;
            if (meet) {
                wlo = fmin(wlo, fmax(mg_v3_get(alo, A), mg_v3_get(blo, A)));
                whi = fmax(whi, fmin(mg_v3_get(ahi, A), mg_v3_get(bhi, A)));
            }
        }
    if (!(whi > wlo))
        return MG_OK;
    box3 *omega = malloc(npairs * sizeof *omega);
    mg_coupling c = {0};
    c.pairs = calloc(npairs, sizeof *c.pairs);
    if (!omega || !c.pairs) {
        free(omega);
        free(c.pairs);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    c.npairs = npairs;
    for (size_t k = 0; k < npairs; k++)
        omega[k] = box_empty(); /* no gap wanted: only the pair overlaps */
    mg_coupling_opts o = mg_coupling_opts_default();
    /* intervals up to an eighth of the range (check: 1/32), a third of the sections: the
     * fillet slivers of tests/test_assembly_exact.c come out within 0.1 % (with 3 Gauss
     * nodes, 1 % low) */
    o.max_step = (whi - wlo) / 8;
    mg_status st = an_exact_metrics(a, NULL, &o, A, omega, npairs, wlo, whi, &c, err);
    for (size_t x = 0, k = 0; x < np && !st; x++)
        for (size_t y = x + 1; y < np; y++, k++) {
            double v = c.pairs[k].overlap;
            if (!*hit && (v > *maxov || v > tol)) {
                *maxov = v;
                *ia = x;
                *ib = y;
                *hit = v > tol;
            }
        }
    free(omega);
    mg_coupling_free(&c);
    return st;
}

mg_assembly_opts mg_assembly_opts_default(void)
{
    return (mg_assembly_opts){.step = 0.5, .cell = 1, .tol = 0.5, .clearance = 1};
}

mg_status mg_assembly_check(const mg_joint *j, const mg_assembly_opts *opt,
                            mg_assembly_report *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    if (!j || j->nparts == 0)
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "joint has no parts");
    double step = opt && opt->step > 0 ? opt->step : 0.5;
    double cell = opt && opt->cell > 0 ? opt->cell : 1.0;
    double tol = opt && opt->tol > 0 ? opt->tol : 0.5;
    double clear = opt && opt->clearance > 0 ? opt->clearance : 1.0;
    out->has_states = j->nstates > 0;
    mg_eval *a = NULL;
    mg_status st = mg_eval_new(j, 0, MG_CUTS_DESIGN, 0, &a, err);
    if (st)
        return st;
    mg_eval_set_memo(a, opt ? opt->memo : NULL);
    size_t np = a->nparts;
    seg_interp *si = calloc(np, sizeof *si);
    row_scratch s = {0};
    if (!si) {
        mg_eval_free(a);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    double prev_key = 0;
    for (size_t seg = 0; seg < j->nstates && !st && !out->collision; seg++) {
        double key = j->states[seg].key;
        double travel = 0;
        for (size_t i = 0; i < np; i++) {
            mg_xform xa = mg_joint_placement(j, i, prev_key), xb = mg_joint_placement(j, i, key);
            interp_init(&si[i], &xa, &xb);
            double t = seg_travel(&a->parts[i], &si[i]);
            if (t > travel)
                travel = t;
        }
        long n = (long)ceil(travel / step);
        if (n < 1)
            n = 1;
        /* the first segment starts at the assembled state, which is tested too */
        for (long m = seg == 0 ? 0 : 1; m <= n && !st; m++) {
            double t = (double)m / (double)n;
            for (size_t i = 0; i < np; i++) {
                mg_xform x = interp_at(&si[i], t);
                set_place(&a->parts[i], &x);
            }
            double ov = 0;
            size_t ia = 0, ib = 0;
            bool hit = false, exact = false;
            /* a state itself (the assembled one, each state reached) exactly, then the
             * rows along the motion, which see what the motion creates */
            if (m == 0 || m == n) {
                st = state_overlap(a, tol, &ov, &ia, &ib, &hit, err);
                exact = hit;
            }
            if (!st && !hit) {
                double sov = ov;
                size_t sa = ia, sb = ib;
                st = config_overlap(a, si, cell, tol, &ov, &ia, &ib, &hit, &s, err);
                if (!hit && sov > ov) {
                    ov = sov;
                    ia = sa;
                    ib = sb;
                }
            }
            if (st)
                break;
            out->steps++;
            if (ov > out->max_overlap)
                out->max_overlap = ov;
            if (hit) {
                out->collision = true;
                out->from_key = prev_key;
                out->to_key = key;
                out->fraction = t;
                out->a = ia;
                out->b = ib;
                out->overlap = ov;
                out->exact = exact;
                break;
            }
        }
        prev_key = key;
    }
    /* separation at the last state */
    if (!st && !out->collision) {
        double last = j->nstates ? j->states[j->nstates - 1].key : 0;
        for (size_t i = 0; i < np; i++) {
            mg_xform x = mg_joint_placement(j, i, last);
            set_place(&a->parts[i], &x);
        }
        out->separated = true;
        out->sep_distance = INFINITY;
        for (size_t i = 0; i < np && !st && out->separated; i++)
            for (size_t k = i + 1; k < np && !st; k++) {
                double dist;
                st = pair_row_distance(&a->parts[i], &a->parts[k], cell, clear, &dist, &s, err);
                if (st)
                    break;
                if (dist < clear) {
                    out->separated = false;
                    out->sep_a = i;
                    out->sep_b = k;
                    out->sep_distance = dist;
                    break;
                }
            }
        if (out->separated)
            out->sep_distance = 0;
    }
    out->ok = !st && out->has_states && !out->collision && out->separated;
    scratch_free(&s);
    free(si);
    mg_eval_free(a);
    return st;
}

void mg_assembly_where(const mg_assembly_report *r, char *buf, size_t n)
{
    if (!buf || n == 0)
        return;
    /* a collision at a state itself reads better than "0% of the way" */
    double key = r->fraction <= 0.0 ? r->from_key : r->to_key;
    if ((r->fraction <= 0.0 || r->fraction >= 1.0) && key == 0.0)
        snprintf(buf, n, "in the assembled state");
    else if (r->fraction <= 0.0 || r->fraction >= 1.0)
        snprintf(buf, n, "at state %g", key);
    else
        snprintf(buf, n, "at %.0f%% of the way from state %g to %g", 100.0 * r->fraction, r->from_key, r->to_key);
}
