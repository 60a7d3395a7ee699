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

#define FOLD_COS -0.99 /* a turn sharper than this (cosine, about 172 degrees) next to a */
#define FOLD_LEN 500.0 /* segment shorter than this x min_len (0.05 r) is a fold */

typedef struct piece {
    double x0, y0, x1, y1;
    double sag;       /* how far the true segment strays from this chord (0 for lines) */
    mg_vertex a, b;   /* the loop segment the piece is a part of, and its sweep range */
    double t0, t1;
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

/* The piece of segment a -> b over sweep fractions [t0, t1], as a chord and the chord's
 * largest distance from the arc (c/2 tan(sweep/4)). */
static piece make_piece(mg_vertex a, mg_vertex b, double t0, double t1)
{
    mg_vec2 q0 = t0 == 0.0 ? (mg_vec2){a.x, a.y} : pseg_point(a, b, t0);
    mg_vec2 q1 = t1 == 1.0 ? (mg_vec2){b.x, b.y} : pseg_point(a, b, t1);
    piece pc = {q0.x, q0.y, q1.x, q1.y, 0.0, a, b, t0, t1, 0, 0};
    if (a.bulge != 0.0)
        pc.sag = 0.5 * hypot(q1.x - q0.x, q1.y - q0.y) * tan(fabs(atan(a.bulge)) * (t1 - t0));
    return pc;
}

static double point_chord_dist(const piece *p, double x, double y)
{
    double hx = p->x1 - p->x0, hy = p->y1 - p->y0, l2 = hx * hx + hy * hy;
    double s = l2 > 0.0 ? fmin(1.0, fmax(0.0, ((x - p->x0) * hx + (y - p->y0) * hy) / l2)) : 0.0;
    return hypot(x - p->x0 - s * hx, y - p->y0 - s * hy);
}

static double chords_dist(const piece *a, const piece *b)
{
    if (pieces_cross(a, b))
        return 0.0;
    return fmin(fmin(point_chord_dist(a, b->x0, b->y0), point_chord_dist(a, b->x1, b->y1)),
                fmin(point_chord_dist(b, a->x0, a->y0), point_chord_dist(b, a->x1, a->y1)));
}

#define TOUCH_DEPTH 24 /* halvings of a piece before two near pieces count as touching */

/* Do the true curves of two pieces come within tol of each other? The chords' distance
 * minus both sagittas bounds the curves' distance from below; the piece that strays
 * more is halved until the bound decides (the chord test alone lets arcs that touch,
 * or cross within a sagitta, through). */
static bool pieces_touch(const piece *a, const piece *b, double tol, int depth)
{
    double d = chords_dist(a, b);
    if (d > a->sag + b->sag + tol)
        return false;
    if (d <= tol || depth == 0)
        return true;
    if (a->sag + b->sag <= 0.0)
        return false;
    const piece *big = a->sag >= b->sag ? a : b, *other = big == a ? b : a;
    double tm = 0.5 * (big->t0 + big->t1);
    piece h0 = make_piece(big->a, big->b, big->t0, tm), h1 = make_piece(big->a, big->b, tm, big->t1);
    return pieces_touch(&h0, other, tol, depth - 1) || pieces_touch(&h1, other, tol, depth - 1);
}

/* A segment seen from one of its ends v: unit tangent leaving v, signed curvature (left
 * turns positive) and arc length. */
typedef struct endview {
    double vx, vy, tx, ty, k, len;
} endview;

static endview view_from(mg_vertex a, mg_vertex b, bool from_end)
{
    double hx = b.x - a.x, hy = b.y - a.y, hl = hypot(hx, hy);
    double psi = 2.0 * atan(a.bulge), ang = from_end ? psi : -psi;
    double c = cos(ang), sn = sin(ang);
    endview e = {a.x, a.y, (c * hx - sn * hy) / hl, (sn * hx + c * hy) / hl, 0.0, pseg_length(a, b)};
    e.k = fabs(a.bulge) < 1e-9 ? 0.0 : 2.0 * psi / e.len;
    if (from_end) { /* travelled backwards: tangent and curvature change sign */
        e.vx = b.x;
        e.vy = b.y;
        e.tx = -e.tx;
        e.ty = -e.ty;
        e.k = -e.k;
    }
    return e;
}

/* Arc length from v to the point x of e's circle (x on it), going along e. */
static double arc_param(const endview *e, double x, double y)
{
    double cx = e->vx - e->ty / e->k, cy = e->vy + e->tx / e->k;
    double ux = e->vx - cx, uy = e->vy - cy, wx = x - cx, wy = y - cy;
    double ang = atan2(ux * wy - uy * wx, ux * wx + uy * wy);
    if (e->k < 0.0)
        ang = -ang;
    if (ang < 0.0)
        ang += 2.0 * MG_PI;
    return ang / fabs(e->k);
}

/* Do two segments that leave the vertex v (the end of a -> v and the start of v -> b)
 * meet again? Exact: the other common point of their circles (or lines) through v. A
 * spike whose two arcs cross right next to v is a fold that no chord test sees (the
 * pieces next to v are adjacent). A cusp (both leave v the same way) folds too. */
static bool segments_fold(mg_vertex a, mg_vertex v, mg_vertex b)
{
    endview e1 = view_from(a, v, true), e2 = view_from(v, b, false);
    double tol = 1e-9 * (e1.len + e2.len);
    double cr = e1.tx * e2.ty - e1.ty * e2.tx, dt = e1.tx * e2.tx + e1.ty * e2.ty;
    if (fabs(cr) <= 1e-12 && dt > 0.0)
        return true; /* cusp: both leave v along one tangent */
    if (e1.k == 0.0 && e2.k == 0.0)
        return false; /* two lines through v meet only there */
    if (e1.k == 0.0 || e2.k == 0.0) {
        const endview *ln = e1.k == 0.0 ? &e1 : &e2, *ar = ln == &e1 ? &e2 : &e1;
        /* the circle's centre c: the line meets it again at v + 2 ((c - v).T) T */
        double s = 2.0 * ((-ar->ty / ar->k) * ln->tx + (ar->tx / ar->k) * ln->ty);
        if (!(s > tol) || s > ln->len + tol)
            return false;
        return arc_param(ar, v.x + s * ln->tx, v.y + s * ln->ty) <= ar->len + tol;
    }
    double c1x = v.x - e1.ty / e1.k, c1y = v.y + e1.tx / e1.k;
    double c2x = v.x - e2.ty / e2.k, c2y = v.y + e2.tx / e2.k;
    double dx = c2x - c1x, dy = c2y - c1y, dl = hypot(dx, dy);
    if (dl <= tol) /* one circle, travelled both ways from v */
        return e1.len + e2.len >= 2.0 * MG_PI / fabs(e1.k) - tol;
    dx /= dl;
    dy /= dl;
    double pr = (v.x - c1x) * dx + (v.y - c1y) * dy;
    double xx = 2.0 * (c1x + pr * dx) - v.x, xy = 2.0 * (c1y + pr * dy) - v.y;
    if (hypot(xx - v.x, xy - v.y) <= tol)
        return false; /* the circles touch at v only (tangent, no cusp) */
    return arc_param(&e1, xx, xy) <= e1.len + tol && arc_param(&e2, xx, xy) <= e2.len + tol;
}

static size_t arc_pieces(mg_vertex a)
{
    return a.bulge == 0.0 ? 1 : (size_t)fmax(2.0, ceil(fabs(4.0 * atan(a.bulge)) / (MG_PI / 16.0)));
}

static bool boxes_apart(const piece *a, const piece *b, double m)
{
    return fmax(a->x0, a->x1) + m < fmin(b->x0, b->x1) || fmax(b->x0, b->x1) + m < fmin(a->x0, a->x1) ||
           fmax(a->y0, a->y1) + m < fmin(b->y0, b->y1) || fmax(b->y0, b->y1) + m < fmin(a->y0, a->y1);
}

static bool shape_valid(const mg_shape *s, double min_len)
{
    size_t np = 0;
    mg_bbox2 bb = mg_shape_bbox(s);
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
            /* a spike (the path turning back on itself) is a fold the crossing test below
             * can miss: its two sides are adjacent, or overlap collinearly */
            mg_vertex c = lp->v[(i + 2) % lp->n];
            mg_vec2 n0 = pseg_normal(a, b, 1.0), n1 = pseg_normal(b, c, 0.0);
            if (lp->n > 2 && n0.x * n1.x + n0.y * n1.y < FOLD_COS &&
                fmin(len, pseg_length(b, c)) < FOLD_LEN * min_len)
                return false;
            if (lp->n > 2 && segments_fold(a, b, c))
                return false;
            np += arc_pieces(a);
        }
        if (!(fabs(oloop_area(lp)) > min_len * min_len))
            return false;
    }
    /* two curves closer than this touch (the kernel's relative tolerance) */
    double tol = 1e-9 * hypot(bb.maxx - bb.minx, bb.maxy - bb.miny);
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
            size_t m = arc_pieces(a);
            for (size_t j = 1; j <= m; j++) {
                pc[k] = make_piece(a, b, (double)(j - 1) / (double)m, j == m ? 1.0 : (double)j / (double)m);
                pc[k].loop = l;
                pc[k].idx = idx++;
                k++;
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
            if (boxes_apart(&pc[i], &pc[j], pc[i].sag + pc[j].sag + tol))
                continue;
            if (pieces_cross(&pc[i], &pc[j]) || pieces_touch(&pc[i], &pc[j], tol, TOUCH_DEPTH))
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

/* ------------------------------------------------------------ rebuilds ---- */

/* The air of a slice: a box well around every part and path, minus every part's fixed
 * region (the bit may move there freely: paths may leave the stock). */
static mg_status slice_air(const mg_slice_problem *p, mg_shape *air, mg_error *err)
{
    memset(air, 0, sizeof *air);
    mg_bbox2 bb = {HUGE_VAL, HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    double rmax = 0.0;
    for (size_t a = 0; a < p->nparts; a++) {
        mg_bbox2 q = mg_shape_bbox(&p->parts[a].fixed);
        bb = (mg_bbox2){fmin(bb.minx, q.minx), fmin(bb.miny, q.miny), fmax(bb.maxx, q.maxx), fmax(bb.maxy, q.maxy)};
    }
    for (size_t i = 0; i < p->ncuts; i++) {
        mg_bbox2 q = mg_shape_bbox(&p->cuts[i].design);
        bb = (mg_bbox2){fmin(bb.minx, q.minx), fmin(bb.miny, q.miny), fmax(bb.maxx, q.maxx), fmax(bb.maxy, q.maxy)};
        rmax = fmax(rmax, p->cuts[i].radius);
    }
    if (!(bb.maxx > bb.minx) || !(bb.maxy > bb.miny))
        return MG_OK;
    double m = 6.0 * rmax + 2.0;
    mg_status st = mg_shape_rect(bb.minx - m, bb.miny - m, bb.maxx + m, bb.maxy + m, air, err);
    for (size_t a = 0; a < p->nparts && st == MG_OK; a++)
        if (p->parts[a].fixed.n)
            st = mg_shape_boolean_into(air, &p->parts[a].fixed, MG_BOOL_DIFFERENCE, err);
    if (st != MG_OK)
        mg_shape_free(air);
    return st;
}

#define SEL_CELL 0.25      /* mm: grid of the exact V that selects the iterate */
#define REBUILD_TOL 0.05   /* a rebuild may change the slice V by this fraction at most */
#define CLEAN_LEN 0.05 /* x r: a rebuilt path keeps no shorter segment (they fold first) */

/* Drop segments shorter than min_len (the merged segment takes the next one's bulge) and
 * loops left with fewer than 3 vertices or no area. */
static void clean_path(mg_shape *s, double min_len)
{
    size_t o = 0;
    for (size_t l = 0; l < s->n; l++) {
        mg_loop *lp = &s->loops[l];
        bool again = true;
        while (again && lp->n >= 3) {
            again = false;
            for (size_t i = 0; i < lp->n && lp->n >= 3; i++) {
                size_t k = (i + 1) % lp->n;
                if (pseg_length(lp->v[i], lp->v[k]) >= min_len)
                    continue;
                lp->v[i].bulge = lp->v[k].bulge;
                memmove(&lp->v[k], &lp->v[k + 1], (lp->n - k - 1) * sizeof *lp->v);
                lp->n--;
                again = true;
            }
        }
        if (lp->n < 3 || !(fabs(oloop_area(lp)) > min_len * min_len)) {
            mg_loop_free(lp);
            continue;
        }
        s->loops[o++] = *lp;
    }
    s->n = o;
}

/* Cut i's path rebuilt at radius r from the region it removes: A = dilate(g, r) ∪ air,
 * g' = erode(A, r) ∩ R0 with R0 the box of g and the design grown by 2 r + 0.5 (so
 * g ⊆ g'). dilate(g', r) ⊆ A and ⊇ dilate(g, r), and air meets no part: inside every
 * part the rebuilt path removes exactly what g did. What changes is the path itself:
 * the kernel's erosion has no folded corner and the vertex count the region needs.
 * out->n == 0: no usable path. */
static mg_status rebuild_path(const mg_slice_problem *p, size_t i, double r, const mg_shape *air, mg_shape *out,
                              mg_error *err)
{
    memset(out, 0, sizeof *out);
    const mg_slice_cut *c = &p->cuts[i];
    if (c->path.n == 0 || !(r > 0.0))
        return MG_OK;
    mg_shape A = {0}, E = {0}, R0 = {0}, fa = {0};
    mg_status st = mg_shape_dilate(&c->path, r, &A, err);
    /* the air the design cut itself reaches into (bounded: a path never creeps into the
     * air step by step; and the loss has nothing to say about air far from the design) */
    if (st == MG_OK && air->n && c->design.n)
        st = mg_shape_dilate(&c->design, r, &fa, err);
    if (st == MG_OK && fa.n)
        st = mg_shape_boolean_into(&fa, air, MG_BOOL_INTERSECTION, err);
    if (st == MG_OK && fa.n)
        st = mg_shape_boolean_into(&A, &fa, MG_BOOL_UNION, err);
    mg_shape_free(&fa);
    if (st == MG_OK)
        st = mg_shape_erode(&A, r, &E, err);
    if (st == MG_OK) {
        mg_bbox2 g = mg_shape_bbox(&c->path), d = mg_shape_bbox(&c->design);
        double m = 2.0 * r + 0.5;
        st = mg_shape_rect(fmin(g.minx, d.minx) - m, fmin(g.miny, d.miny) - m, fmax(g.maxx, d.maxx) + m,
                           fmax(g.maxy, d.maxy) + m, &R0, err);
    }
    if (st == MG_OK && E.n)
        st = mg_shape_boolean(&E, &R0, MG_BOOL_INTERSECTION, out, err);
    mg_shape_free(&A);
    mg_shape_free(&E);
    mg_shape_free(&R0);
    if (st != MG_OK)
        mg_shape_free(out);
    else
        clean_path(out, CLEAN_LEN * r);
    return st;
}

mg_status mg_slice_rebuild_path(const mg_slice_problem *p, size_t cut, double r, mg_shape *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    if (cut >= p->ncuts)
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "slice cut %zu of %zu", cut, p->ncuts);
    if (!(r > 0.0) || !isfinite(r))
        return mg_fail(err, MG_ERR_INPUT, NULL, 0, 0, "rebuild radius must be positive (got %g)", r);
    mg_shape air = {0};
    mg_status st = slice_air(p, &air, err);
    if (st == MG_OK)
        st = rebuild_path(p, cut, r, &air, out, err);
    mg_shape_free(&air);
    return st;
}

/* ------------------------------------------------------------- optimiser ---- */

static double lr_hold(const mg_opt_options *o, int k, int hold)
{
    double f = hold > 0 ? (double)k / (double)hold : 1.0;
    if (f > 1.0)
        f = 1.0;
    double lo = o->lr_final > 0.0 ? o->lr_final : 1.0;
    return o->lr * (lo + (1.0 - lo) * 0.5 * (1.0 + cos(MG_PI * f)));
}

/* AdamW state, one entry per variable; per-cut blocks are contiguous in cut order. */
typedef struct ostate {
    size_t n;
    double *x, *x0, *g, *m1, *m2, *step, *trial;
    int *tk;        /* Adam steps taken by the variable (bias correction after a reset) */
    bool *isbulge, *fixed;
} ostate;

static void ostate_free(ostate *s)
{
    free(s->x);
    free(s->x0);
    free(s->g);
    free(s->m1);
    free(s->m2);
    free(s->step);
    free(s->trial);
    free(s->tk);
    free(s->isbulge);
    free(s->fixed);
    memset(s, 0, sizeof *s);
}

static bool ostate_alloc(ostate *s, size_t n)
{
    memset(s, 0, sizeof *s);
    s->n = n;
    s->x = calloc(n + 1, sizeof *s->x);
    s->x0 = calloc(n + 1, sizeof *s->x0);
    s->g = calloc(n + 1, sizeof *s->g);
    s->m1 = calloc(n + 1, sizeof *s->m1);
    s->m2 = calloc(n + 1, sizeof *s->m2);
    s->step = calloc(n + 1, sizeof *s->step);
    s->trial = calloc(n + 1, sizeof *s->trial);
    s->tk = calloc(n + 1, sizeof *s->tk);
    s->isbulge = calloc(n + 1, sizeof *s->isbulge);
    s->fixed = calloc(n + 1, sizeof *s->fixed);
    if (!s->x || !s->x0 || !s->g || !s->m1 || !s->m2 || !s->step || !s->trial || !s->tk || !s->isbulge ||
        !s->fixed) {
        ostate_free(s);
        return false;
    }
    for (size_t k = 2; k < n; k += 3)
        s->isbulge[k] = true;
    return true;
}

/* off[i] = first variable of cut i (off[ncuts] = total) */
static void var_offsets(const mg_slice_problem *p, size_t *off)
{
    size_t k = 0;
    for (size_t i = 0; i < p->ncuts; i++) {
        off[i] = k;
        if (!p->cuts[i].frozen)
            k += 3 * mg_shape_vertex_count(&p->cuts[i].path);
    }
    off[p->ncuts] = k;
}

/* After the paths of the cuts with reset[i] were replaced: a new state whose other cuts
 * keep theirs (old_off: the offsets before), the replaced ones start afresh (anchor of the
 * weight decay = their new path, no moments). */
static bool ostate_remap(ostate *s, const mg_slice_problem *p, const size_t *old_off, const bool *reset,
                         const bool *stuck)
{
    size_t nc = p->ncuts;
    size_t *off = calloc(nc + 1, sizeof *off);
    ostate t;
    if (!off)
        return false;
    var_offsets(p, off);
    if (!ostate_alloc(&t, off[nc])) {
        free(off);
        return false;
    }
    mg_slice_get_vars(p, t.x);
    memcpy(t.x0, t.x, t.n * sizeof *t.x);
    for (size_t i = 0; i < nc; i++) {
        size_t m = off[i + 1] - off[i];
        for (size_t k = 0; k < m; k++)
            t.fixed[off[i] + k] = stuck[i];
        if (reset[i] || m != old_off[i + 1] - old_off[i])
            continue;
        size_t a = old_off[i], b = off[i];
        memcpy(&t.x0[b], &s->x0[a], m * sizeof *t.x0);
        memcpy(&t.m1[b], &s->m1[a], m * sizeof *t.m1);
        memcpy(&t.m2[b], &s->m2[a], m * sizeof *t.m2);
        memcpy(&t.tk[b], &s->tk[a], m * sizeof *t.tk);
    }
    free(off);
    ostate_free(s);
    *s = t;
    return true;
}

/* Rebuild the paths of the cuts marked in `which` at their current radii; with
 * only_new_topology, a cut keeps its path when the rebuilt one has as many loops and
 * vertices. A cut whose rebuilt path is unusable is marked stuck (held for the rest of
 * the run). Returns how many paths were replaced, or -1 on error. */
static int rebuild_cuts(mg_slice_problem *p, sctx *c, ostate *s, const mg_shape *air, const bool *which,
                        bool only_new_topology, bool *stuck, mg_error *err)
{
    size_t nc = p->ncuts;
    size_t *old = calloc(nc + 1, sizeof *old);
    bool *reset = calloc(nc + 1, sizeof *reset);
    int count = 0;
    if (!old || !reset) {
        free(old);
        free(reset);
        return -1;
    }
    var_offsets(p, old);
    mg_slice_set_vars(p, s->x);
    for (size_t i = 0; i < nc; i++) {
        if (!which[i] || p->cuts[i].frozen || stuck[i])
            continue;
        mg_shape g = {0};
        if (rebuild_path(p, i, c->rad[i], air, &g, err) != MG_OK) {
            count = -1;
            break;
        }
        bool same = g.n == p->cuts[i].path.n && mg_shape_vertex_count(&g) == mg_shape_vertex_count(&p->cuts[i].path);
        if (only_new_topology && same) {
            mg_shape_free(&g);
            continue;
        }
        if (g.n == 0 || !shape_valid(&g, 1e-4 * c->rmax)) {
            mg_shape_free(&g);
            if (!only_new_topology)
                stuck[i] = true;
            continue;
        }
        /* the projection must remove what the path removed: checked on the slice's V
         * (the optimiser's own distance), else the cut is held where it is */
        double ov0 = 0.0, gp0 = 0.0, ov1 = 0.0, gp1 = 0.0;
        mg_shape keep = p->cuts[i].path;
        bool same_v = mg_slice_violation(p, SEL_CELL, &ov0, &gp0, err) == MG_OK;
        p->cuts[i].path = g;
        same_v = same_v && mg_slice_violation(p, SEL_CELL, &ov1, &gp1, err) == MG_OK &&
                 fabs(ov1 - ov0) + fabs(gp1 - gp0) <= REBUILD_TOL * (1.0 + ov0 + gp0);
        if (!same_v) {
            p->cuts[i].path = keep;
            mg_shape_free(&g);
            if (!only_new_topology)
                stuck[i] = true;
            continue;
        }
        mg_shape_free(&keep);
        reset[i] = true;
        count++;
    }
    if (count > 0 && (sctx_layout(c) != MG_OK || !ostate_remap(s, p, old, reset, stuck)))
        count = -1;
    else if (count == 0) {
        /* stuck marks may have changed */
        for (size_t i = 0; i < nc; i++)
            for (size_t k = old[i]; k < old[i + 1]; k++)
                s->fixed[k] = stuck[i];
    }
    free(old);
    free(reset);
    return count;
}

/* Shapes of every cut's path (a saved iterate). */
static void paths_free(mg_shape *g, size_t n)
{
    for (size_t i = 0; g && i < n; i++)
        mg_shape_free(&g[i]);
}

static mg_status paths_save(const mg_slice_problem *p, mg_shape *g, mg_error *err)
{
    mg_status st = MG_OK;
    for (size_t i = 0; i < p->ncuts && st == MG_OK; i++) {
        mg_shape_free(&g[i]);
        st = mg_shape_copy(&g[i], &p->cuts[i].path, err);
    }
    return st;
}

/* Orientation sign of every loop of the non-frozen paths (a step must keep them). */
static double *loop_signs(const mg_slice_problem *p)
{
    size_t nl = 0;
    for (size_t i = 0; i < p->ncuts; i++)
        nl += p->cuts[i].path.n;
    double *s = calloc(nl + 1, sizeof *s);
    size_t k = 0;
    for (size_t i = 0; s && i < p->ncuts; i++)
        for (size_t l = 0; l < p->cuts[i].path.n; l++)
            s[k++] = oloop_area(&p->cuts[i].path.loops[l]) >= 0.0 ? 1.0 : -1.0;
    return s;
}

static bool try_step(mg_slice_problem *p, const mg_opt_options *o, ostate *s, double min_len, const double *sign0,
                     mg_opt_report *R);

/* One AdamW step with the step-halving safeguard; false when every halving failed. */
static bool adam_step(mg_slice_problem *p, const mg_opt_options *o, ostate *s, double lr, double min_len,
                      const double *sign0, mg_opt_report *R)
{
    double lr_b = o->unit_mm > 0.0 ? 1.0 / o->unit_mm : 1.0;
    double b1 = o->beta1, b2 = o->beta2;
    for (size_t k = 0; k < s->n; k++) {
        if (s->fixed[k]) {
            s->step[k] = 0.0;
            continue;
        }
        double gk = isfinite(s->g[k]) ? s->g[k] : 0.0;
        s->m1[k] = b1 * s->m1[k] + (1.0 - b1) * gk;
        s->m2[k] = b2 * s->m2[k] + (1.0 - b2) * gk * gk;
        s->tk[k]++;
        double c1 = 1.0 - pow(b1, s->tk[k]), c2 = 1.0 - pow(b2, s->tk[k]);
        double lk = s->isbulge[k] ? lr * lr_b : lr;
        s->step[k] = lk * ((s->m1[k] / c1) / (sqrt(s->m2[k] / c2) + o->adam_eps) + o->weight_decay * (s->x[k] - s->x0[k]));
    }
    return try_step(p, o, s, min_len, sign0, R);
}

/* The step s->step, halved up to o->max_halvings times until the paths stay valid. */
static bool try_step(mg_slice_problem *p, const mg_opt_options *o, ostate *s, double min_len, const double *sign0,
                     mg_opt_report *R)
{
    double scale = 1.0;
    for (int h = 0; h <= o->max_halvings; h++) {
        for (size_t k = 0; k < s->n; k++)
            s->trial[k] = s->x[k] - scale * s->step[k];
        mg_slice_set_vars(p, s->trial);
        if (mg_slice_paths_valid(p, min_len) && orientations_kept(p, sign0)) {
            memcpy(s->x, s->trial, s->n * sizeof *s->x);
            return true;
        }
        scale *= 0.5;
        R->halvings++;
    }
    mg_slice_set_vars(p, s->x);
    return false;
}

/* The step again with the cuts marked in `hold` left where they are (their part of the
 * step zeroed): a cut whose rebuilds are spent waits while the others move. */
static bool held_step(mg_slice_problem *p, const mg_opt_options *o, ostate *s, const bool *hold, double min_len,
                      const double *sign0, mg_opt_report *R)
{
    size_t *off = calloc(p->ncuts + 1, sizeof *off);
    if (!off)
        return false;
    var_offsets(p, off);
    for (size_t i = 0; i < p->ncuts; i++)
        if (hold[i])
            for (size_t k = off[i]; k < off[i + 1]; k++)
                s->step[k] = 0.0;
    free(off);
    return try_step(p, o, s, min_len, sign0, R);
}

/* Which cuts the full step breaks (their trial path is invalid): those are rebuilt. */
static void broken_cuts(mg_slice_problem *p, const ostate *s, double min_len, bool *which)
{
    for (size_t k = 0; k < s->n; k++)
        s->trial[k] = s->x[k] - s->step[k];
    mg_slice_set_vars(p, s->trial);
    for (size_t i = 0; i < p->ncuts; i++)
        which[i] = !p->cuts[i].frozen && !shape_valid(&p->cuts[i].path, min_len);
    mg_slice_set_vars(p, s->x);
}

static mg_status slice_areas(const mg_slice_problem *p, double cell, double *overlap, double *gap, double *dev,
                             mg_error *err);

#define REBUILD_MAX 3      /* rebuilds of one cut's path per run; then it is held on a rejected step */
#define SEL_EVERY 10       /* iterations between selection candidates at the final radius */
#define SETTLE_REL 5e-3    /* the loss has settled: it fell by less than this fraction */
#define SETTLE_PATIENCE 3  /* ... or this many accepted steps at the current radius */

/* The radius fraction u in [0, 1] of the ramp (0: start radius, 1: target). */
static void set_radii(const mg_slice_problem *p, sctx *c, double u)
{
    for (size_t i = 0; i < p->ncuts; i++) {
        double r1 = p->cuts[i].radius, r0 = p->cuts[i].start_radius;
        c->rad[i] = r0 > 0.0 && r0 < r1 ? r0 + (r1 - r0) * u : r1;
    }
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
    R.best_violation = NAN;
    sctx c;
    mg_status st = sctx_init(&c, p, o, err);
    if (st != MG_OK)
        return st;
    size_t nc = p->ncuts;
    ostate s;
    memset(&s, 0, sizeof s);
    mg_shape air = {0};
    mg_shape *best = calloc(nc + 1, sizeof *best);
    bool *stuck = calloc(nc + 1, sizeof *stuck), *which = calloc(nc + 1, sizeof *which);
    bool *held_cut = calloc(nc + 1, sizeof *held_cut);
    int *nrebuilt = calloc(nc + 1, sizeof *nrebuilt);
    double *sign0 = NULL;
    if (!best || !stuck || !which || !held_cut || !nrebuilt || !ostate_alloc(&s, c.nvars)) {
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        goto done;
    }
    st = slice_air(p, &air, err);
    if (st != MG_OK)
        goto done;
    mg_slice_get_vars(p, s.x);
    memcpy(s.x0, s.x, s.n * sizeof *s.x);
    sign0 = loop_signs(p);
    if (!sign0) {
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        goto done;
    }
    double min_len = 1e-4 * c.rmax;
    sctx_eval(&c, MG_TERM_ALL, NULL);
    R.initial = c.t;
    /* Schedule (docs/optimize.md §1.3): the radius advances by du only after an accepted
     * step once the loss has settled at the current radius, never after a rejected step;
     * then `hold` iterations at the target radius. */
    bool ramp = false;
    for (size_t i = 0; i < nc; i++)
        if (!p->cuts[i].frozen && p->cuts[i].start_radius > 0.0 && p->cuts[i].start_radius < p->cuts[i].radius)
            ramp = true;
    int T = o->iterations;
    int ramp_it = (int)ceil(o->ramp * (double)T);
    if (ramp_it < 1)
        ramp_it = 1;
    int hold = ramp ? T - ramp_it : T;
    if (hold < 1)
        hold = 1;
    double u = ramp ? 0.0 : 1.0, du = 1.0 / (double)ramp_it;
    int max_it = ramp ? hold + 3 * ramp_it : hold;
    int at_radius = 0, held = 0;
    double prev = HUGE_VAL, bestV = HUGE_VAL, bestL = HUGE_VAL, bestD = HUGE_VAL, Vcap = HUGE_VAL;
    bool have_best = false;
    for (int it = 0;; it++) {
        set_radii(p, &c, u);
        bool last = held >= hold || it >= max_it;
        sctx_eval(&c, MG_TERM_ALL, last ? NULL : s.g);
        if (!isfinite(c.t.total))
            break; /* numerical trouble: stop with the best iterate so far */
        if (u >= 1.0 && (held % SEL_EVERY == 0 || last)) {
            double ov = 0.0, gp = 0.0, dv = 0.0;
            mg_slice_set_vars(p, s.x);
            st = slice_areas(p, SEL_CELL, &ov, &gp, o->refine ? &dv : NULL, err);
            if (st != MG_OK)
                goto done;
            double V = ov + gp;
            bool better;
            if (o->refine) {
                /* the refinement (docs/optimize.md §2.2): the start fits; an iterate may
                 * give up at most the slack of V against it, and the lowest deviation wins */
                if (!have_best)
                    Vcap = V + OPT_REFINE_SLACK / (p->weight > 0.0 ? p->weight : 1.0);
                better = V <= Vcap && (!have_best || dv < bestD - 1e-9 || (dv <= bestD + 1e-9 && V < bestV));
            } else {
                better = !have_best || V < bestV - 1e-9 || (V <= bestV + 1e-9 && c.t.total < bestL);
            }
            if (better) {
                bestD = dv;
                st = paths_save(p, best, err);
                if (st != MG_OK)
                    goto done;
                bestV = V;
                bestL = c.t.total;
                R.best_iter = it;
                have_best = true;
            }
        }
        if (o->progress)
            o->progress(o->progress_user, "optimise", it < T ? it : T - 1, T, c.t.total);
        if (last)
            break;
        double lr = u >= 1.0 ? lr_hold(o, held, hold) : o->lr;
        bool ok = adam_step(p, o, &s, lr, min_len, sign0, &R);
        int rebuilt = 0;
        if (!ok) {
            /* the step breaks a path: project the broken ones onto valid paths that remove
             * the same material (rebuild_path), fresh optimiser state for them */
            R.rejected_steps++;
            broken_cuts(p, &s, min_len, which);
            /* a cut rebuilt REBUILD_MAX times is held instead (each rebuild checks the
             * slice's V twice: a path that folds at every step made a run 10x slower) */
            bool any_held = false, any_rebuild = false;
            for (size_t i = 0; i < nc; i++) {
                held_cut[i] = which[i] && nrebuilt[i] >= REBUILD_MAX;
                which[i] = which[i] && !held_cut[i];
                nrebuilt[i] += which[i];
                any_held = any_held || held_cut[i];
                any_rebuild = any_rebuild || which[i];
            }
            if (any_rebuild)
                rebuilt = rebuild_cuts(p, &c, &s, &air, which, false, stuck, err);
            else if (any_held)
                ok = held_step(p, o, &s, held_cut, min_len, sign0, &R);
        } else if (o->rebuild_every > 0 && (it + 1) % o->rebuild_every == 0) {
            for (size_t i = 0; i < nc; i++)
                which[i] = true;
            rebuilt = rebuild_cuts(p, &c, &s, &air, which, true, stuck, err);
        }
        if (rebuilt < 0) {
            if (err && err->msg[0] == 0)
                mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
            st = MG_ERR_NOMEM;
            goto done;
        }
        if (rebuilt > 0) {
            R.rebuilds += rebuilt;
            free(sign0);
            sign0 = loop_signs(p);
            if (!sign0) {
                st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
                goto done;
            }
        }
        if (u >= 1.0) {
            held++;
        } else if (it + 1 >= max_it - hold) {
            u = 1.0; /* the ramp's budget is spent: the target radius, then the hold */
        } else if (ok && rebuilt == 0) {
            at_radius++;
            bool settled = prev - c.t.total < SETTLE_REL * fabs(prev) || at_radius >= SETTLE_PATIENCE;
            if (settled || it >= 2 * ramp_it) {
                u = fmin(1.0, u + du);
                at_radius = 0;
            }
        }
        prev = c.t.total;
        R.iterations = it + 1;
    }
    if (have_best) {
        for (size_t i = 0; i < nc; i++) {
            mg_shape_free(&p->cuts[i].path);
            p->cuts[i].path = best[i];
            best[i] = (mg_shape){0};
        }
        st = sctx_layout(&c);
        if (st != MG_OK) {
            st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
            goto done;
        }
        R.best_violation = bestV;
    } else {
        mg_slice_set_vars(p, s.x);
    }
    set_radii(p, &c, 1.0);
    sctx_eval(&c, MG_TERM_ALL, NULL);
    R.final = c.t;
    if (rep)
        *rep = R;
done:
    ostate_free(&s);
    paths_free(best, nc);
    free(best);
    free(stuck);
    free(which);
    free(held_cut);
    free(nrebuilt);
    free(sign0);
    mg_shape_free(&air);
    sctx_free(&c);
    return st;
}

/* ------------------------------------------------------------- violation ---- */

/* A box that surely holds shape s: per segment its chord's box grown by the sagitta
 * (a sweep up to 180 degrees lies there) or, for a longer arc, by its circle's diameter
 * (every point of the circle is within 2 R of an end). */
static mg_bbox2 safe_box(const mg_shape *s)
{
    mg_bbox2 b = {HUGE_VAL, HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    for (size_t l = 0; l < s->n; l++)
        for (size_t i = 0; i < s->loops[l].n; i++) {
            mg_vertex a = s->loops[l].v[i], e = s->loops[l].v[(i + 1) % s->loops[l].n];
            double bu = fabs(a.bulge), c = hypot(e.x - a.x, e.y - a.y);
            double g = bu <= 1.0 ? 0.5 * bu * c : 0.5 * c * (1.0 + bu * bu) / bu; /* sagitta; 2 R */
            b.minx = fmin(b.minx, fmin(a.x, e.x) - g);
            b.miny = fmin(b.miny, fmin(a.y, e.y) - g);
            b.maxx = fmax(b.maxx, fmax(a.x, e.x) + g);
            b.maxy = fmax(b.maxy, fmax(a.y, e.y) + g);
        }
    return b;
}

#define BOX_MARGIN 1e-6 /* mm: a point this far outside a safe box is surely outside its shape */

static bool off_box(mg_bbox2 b, double m, mg_vec2 x)
{
    m += BOX_MARGIN;
    return x.x < b.minx - m || x.x > b.maxx + m || x.y < b.miny - m || x.y > b.maxy + m;
}

/* The sign tests of slice_areas, each equal to the sign of sctx_part_sdf / sctx_design_sdf
 * (max(sdf_F, ...) < 0: every term negative), skipping the terms that a box proves
 * negative and stopping at the first that is not. vF: sdf_F(x), NAN before it is known. */
typedef struct area_boxes {
    mg_bbox2 *part, *path, *design;
} area_boxes;

static double fixed_sdf(const mg_slice_problem *p, const area_boxes *B, size_t a, mg_vec2 x, double *vF)
{
    if (isnan(*vF))
        *vF = off_box(B->part[a], 0.0, x) ? HUGE_VAL : oshape_sdf(&p->parts[a].fixed, x, NULL);
    return *vF;
}

static bool part_holds(const sctx *c, const area_boxes *B, size_t a, mg_vec2 x, double *vF)
{
    const mg_slice_problem *p = c->p;
    if (!(fixed_sdf(p, B, a, x, vF) < 0.0))
        return false;
    for (size_t j = 0; j < p->ncuts; j++) {
        if (p->cuts[j].part != a || p->cuts[j].path.n == 0 || off_box(B->path[j], c->rad[j], x))
            continue;
        if (c->rad[j] - oshape_sdf(&p->cuts[j].path, x, NULL) >= 0.0)
            return false;
    }
    return true;
}

static bool design_holds(const mg_slice_problem *p, const area_boxes *B, size_t a, mg_vec2 x, double *vF)
{
    if (!(fixed_sdf(p, B, a, x, vF) < 0.0))
        return false;
    for (size_t j = 0; j < p->ncuts; j++) {
        if (p->cuts[j].part != a || p->cuts[j].design.n == 0 || off_box(B->design[j], 0.0, x))
            continue;
        if (-oshape_sdf(&p->cuts[j].design, x, NULL) >= 0.0)
            return false;
    }
    return true;
}

/* Overlap and gap areas on a grid of `cell`; with dev, also the deviation area: what
 * each part holds unlike its design (the 2D form of D), summed over the parts. */
static mg_status slice_areas(const mg_slice_problem *p, double cell, double *overlap, double *gap, double *dev,
                             mg_error *err)
{
    *overlap = 0.0;
    *gap = 0.0;
    if (dev)
        *dev = 0.0;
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
    area_boxes B = {calloc(p->nparts + 1, sizeof *B.part), calloc(p->ncuts + 1, sizeof *B.path),
                    calloc(p->ncuts + 1, sizeof *B.design)};
    double *vF = calloc(p->nparts + 1, sizeof *vF);
    if (!B.part || !B.path || !B.design || !vF) {
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        goto done;
    }
    for (size_t a = 0; a < p->nparts; a++)
        B.part[a] = safe_box(&p->parts[a].fixed);
    for (size_t j = 0; j < p->ncuts; j++) {
        B.path[j] = safe_box(&p->cuts[j].path);
        B.design[j] = safe_box(&p->cuts[j].design);
    }
    double ov = 0.0, gp = 0.0, dv = 0.0, a2 = cell * cell;
    for (long iy = 0; iy < ny; iy++) {
        double rov = 0.0, rgp = 0.0, rdv = 0.0;
        for (long ix = 0; ix < nx; ix++) {
            mg_vec2 x = {bb.minx + ((double)ix + 0.5) * cell, bb.miny + ((double)iy + 0.5) * cell};
            int cnt = 0;
            bool design = false;
            for (size_t a = 0; a < p->nparts; a++) {
                vF[a] = NAN;
                bool held = part_holds(&c, &B, a, x, &vF[a]);
                cnt += held;
                if (dev) {
                    bool in_design = design_holds(p, &B, a, x, &vF[a]);
                    design = design || in_design;
                    rdv += held != in_design ? a2 : 0.0;
                }
            }
            /* the gap needs the design only where no part holds x */
            for (size_t a = 0; !dev && cnt == 0 && !design && a < p->nparts; a++)
                design = design_holds(p, &B, a, x, &vF[a]);
            if (cnt >= 2)
                rov += a2;
            else if (cnt == 0 && design)
                rgp += a2;
        }
        ov += rov;
        gp += rgp;
        dv += rdv;
    }
    *overlap = ov;
    *gap = gp;
    if (dev)
        *dev = dv;
done:
    free(B.part);
    free(B.path);
    free(B.design);
    free(vF);
    sctx_free(&c);
    return st;
}

mg_status mg_slice_violation(const mg_slice_problem *p, double cell, double *overlap, double *gap,
                             mg_error *err)
{
    return slice_areas(p, cell, overlap, gap, NULL, err);
}
