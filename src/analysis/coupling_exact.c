/* Coupling metrics, exact pass: 2D booleans on exact sections, integrated with
 * Gauss-Legendre between the breakpoints where the sections change. */
#include "coupling.h"

#include <stdlib.h>
#include <string.h>


typedef struct slice_res {
    double overlap, gap, dev, bnd;
    double *pov, *pgap; /* per pair */
    mg_status st;
    mg_error err;
} slice_res;

static void plane_frame(int A, double w, mg_frame *f)
{
    int U = (A + 1) % 3, V = (A + 2) % 3;
    f->origin = mg_v3_scale(axis_vec(A), w);
    f->u = axis_vec(U);
    f->v = axis_vec(V);
    f->n = axis_vec(A);
}

static mg_status omega_rect(const box3 *b, int A, double w, mg_shape *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    if (box_is_empty(b) || w < mg_v3_get(b->lo, A) || w > mg_v3_get(b->hi, A))
        return MG_OK;
    int U = (A + 1) % 3, V = (A + 2) % 3;
    return mg_shape_rect(mg_v3_get(b->lo, U), mg_v3_get(b->lo, V), mg_v3_get(b->hi, U), mg_v3_get(b->hi, V), out, err);
}

/* What a slice computes from the model's parts alone, or from the design's alone, does
 * not depend on Omega; the evaluations of the optimiser's attempts and of the
 * benchmark's methods slice the same design, and often the same parts, at mostly the
 * same heights. Those results go through the memo of the model's parts (mg_memo): a hit
 * is a copy of the very shape the boolean made, so every figure stays the same bit for
 * bit. Keys: a tag, the digests of the parts involved, the plane and the flattening
 * tolerance. */
#define KEY_DEV 0x6578616374000001ULL /* S_i n T_i; also the per-part digests */
#define KEY_US (KEY_DEV + 1)           /* union of the model's sections */
#define KEY_UT (KEY_DEV + 2)           /* union of the design's sections */
#define KEY_PAIR (KEY_DEV + 3)         /* S_x n S_y */
#define KEY_TPAIR (KEY_DEV + 4)        /* T_x u T_y */

typedef struct slice_keys {
    mg_memo *memo; /* NULL: no memo, every boolean is made */
    mg_digest *pa, *pd; /* per part: the model's and the design's */
} slice_keys;

static mg_digest part_digest(const mg_eval_part *p)
{
    mg_digest d = mg_digest_start(KEY_DEV);
    mg_digest_part(&d, p);
    return d;
}

/* The key of result `tag` made of parts ids[0..n) of the digests dg, in plane P. */
static mg_digest slice_key(uint64_t tag, const mg_digest *dg, const size_t *ids, size_t n, const mg_frame *P,
                           double ftol)
{
    mg_digest k = mg_digest_start(tag);
    for (size_t i = 0; i < n; i++) {
        mg_digest_word(&k, dg[ids[i]].a);
        mg_digest_word(&k, dg[ids[i]].b);
    }
    mg_digest_frame(&k, P);
    mg_digest_double(&k, ftol);
    return k;
}

/* *out from the memo under key, or made by make(ctx) and stored. */
typedef mg_status (*slice_make_fn)(const void *ctx, mg_shape *out, mg_error *err);

static mg_status memo_shape(mg_memo *memo, mg_digest key, slice_make_fn make, const void *ctx, mg_shape *out,
                            mg_error *err)
{
    mg_shape v[MG_MEMO_SHAPES];
    mg_status st;
    if (memo && mg_memo_get(memo, key, v, &st, err)) {
        *out = v[0];
        for (int k = 1; k < MG_MEMO_SHAPES; k++)
            mg_shape_free(&v[k]);
        return st;
    }
    st = make(ctx, out, err);
    if (!st && memo) {
        memset(v, 0, sizeof v);
        v[0] = *out;
        mg_memo_put(memo, key, v);
    }
    return st;
}

typedef struct bool_args {
    const mg_shape *x, *y;
    mg_boolop op;
} bool_args;

static mg_status make_bool(const void *ctx, mg_shape *out, mg_error *err)
{
    const bool_args *b = ctx;
    return an_bool(b->x, b->y, b->op, out, err);
}

/* The union of s[0..n) in order (an empty shape for n = 0). */
typedef struct union_args {
    const mg_shape *s;
    size_t n;
} union_args;

static mg_status make_union(const void *ctx, mg_shape *out, mg_error *err)
{
    const union_args *u = ctx;
    memset(out, 0, sizeof *out);
    mg_status st = MG_OK;
    for (size_t i = 0; i < u->n && !st; i++)
        st = an_bool_acc(out, &u->s[i], MG_BOOL_UNION, err);
    if (st)
        mg_shape_free(out);
    return st;
}

/* x op y through the memo under result `tag` of parts (i, j) of the digests dg. */
static mg_status keyed_bool(const slice_keys *K, uint64_t tag, const mg_digest *dg, size_t i, size_t j,
                            const mg_frame *P, double ftol, const mg_shape *x, const mg_shape *y, mg_boolop op,
                            mg_shape *out, mg_error *err)
{
    const size_t ids[2] = {i, j};
    bool_args b = {x, y, op};
    mg_digest key = K->memo ? slice_key(tag, dg, ids, 2, P, ftol) : (mg_digest){0, 0};
    return memo_shape(K->memo, key, make_bool, &b, out, err);
}

/* The union of all n sections s (the parts of dg) through the memo. */
static mg_status keyed_union(const slice_keys *K, uint64_t tag, const mg_digest *dg, size_t n, const mg_frame *P,
                             double ftol, const mg_shape *s, mg_shape *out, mg_error *err)
{
    size_t *ids = K->memo ? malloc((n ? n : 1) * sizeof *ids) : NULL;
    for (size_t i = 0; ids && i < n; i++)
        ids[i] = i;
    union_args u = {s, n};
    mg_digest key = ids ? slice_key(tag, dg, ids, n, P, ftol) : (mg_digest){0, 0};
    mg_status st = memo_shape(ids ? K->memo : NULL, key, make_union, &u, out, err);
    free(ids);
    return st;
}

static mg_status exact_slice(const mg_eval *a, const mg_eval *d, int A, double w, const box3 *omega_pairs,
                             size_t npairs, double ftol, const slice_keys *K, slice_res *r)
{
    const size_t np = a->nparts;
    const bool two = np == 2;
    mg_frame P;
    plane_frame(A, w, &P);
    mg_error *err = &r->err;
    mg_shape *S = calloc(np, sizeof *S), *T = calloc(np, sizeof *T);
    mg_shape US = {0}, UT = {0}, OV = {0}, OM = {0}, tmp = {0}, tmp2 = {0};
    mg_status st = (S && T) ? MG_OK : mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t i = 0; i < np && !st; i++) {
        st = mg_eval_part_section(&a->parts[i], &P, ftol, &S[i], err);
        if (!st)
            st = mg_eval_part_section(&d->parts[i], &P, ftol, &T[i], err);
        if (!st) {
            /* deviation: |S| + |T| - 2 |S n T|; keyed by the model's part i and the design's */
            bool_args b = {&S[i], &T[i], MG_BOOL_INTERSECTION};
            mg_digest key = {0, 0};
            if (K->memo) {
                const mg_digest two_parts[2] = {K->pa[i], K->pd[i]};
                const size_t ids[2] = {0, 1};
                key = slice_key(KEY_DEV, two_parts, ids, 2, &P, ftol);
            }
            st = memo_shape(K->memo, key, make_bool, &b, &tmp, err);
            if (!st)
                r->dev += fmax(0, mg_shape_area(&S[i]) + mg_shape_area(&T[i]) - 2 * mg_shape_area(&tmp));
            mg_shape_free(&tmp);
        }
    }
    if (!st)
        st = keyed_union(K, KEY_US, K->pa, np, &P, ftol, S, &US, err);
    if (!st)
        st = keyed_union(K, KEY_UT, K->pd, np, &P, ftol, T, &UT, err);
    for (size_t x = 0; x < np && !st; x++)
        for (size_t y = x + 1; y < np && !st; y++) {
            size_t k = pair_index(x, y, np);
            st = keyed_bool(K, KEY_PAIR, K->pa, x, y, &P, ftol, &S[x], &S[y], MG_BOOL_INTERSECTION, &tmp, err);
            if (!st) {
                r->pov[k] = mg_shape_area(&tmp);
                if (np > 2)
                    st = an_bool_acc(&OV, &tmp, MG_BOOL_UNION, err);
                else {
                    r->overlap = r->pov[k];
                    r->bnd += mg_shape_perimeter(&tmp);
                }
            }
            mg_shape_free(&tmp);
            if (st)
                break;
            mg_shape om;
            st = omega_rect(&omega_pairs[k], A, w, &om, err);
            if (!st && om.n > 0) {
                if (!two)
                    st = an_bool_acc(&OM, &om, MG_BOOL_UNION, err);
                /* pair gap; with two parts T_x u T_y is UT, made by the same call on a copy of
                 * T_x, so it is taken from there */
                if (!st && !two)
                    st = keyed_bool(K, KEY_TPAIR, K->pd, x, y, &P, ftol, &T[x], &T[y], MG_BOOL_UNION, &tmp, err);
                if (!st)
                    st = an_bool(two ? &UT : &tmp, &om, MG_BOOL_INTERSECTION, &tmp2, err);
                mg_shape_free(&tmp);
                if (!st)
                    st = an_bool(&tmp2, &US, MG_BOOL_DIFFERENCE, &tmp, err);
                if (!st)
                    r->pgap[k] = mg_shape_area(&tmp);
                /* with two parts OM is a copy of om: the whole gap is this pair's, the
                 * same calls on the same shapes */
                if (!st && two) {
                    r->gap = r->pgap[k];
                    r->bnd += mg_shape_perimeter(&tmp);
                }
                mg_shape_free(&tmp);
                mg_shape_free(&tmp2);
            }
            mg_shape_free(&om);
        }
    if (!st && np > 2) {
        r->overlap = mg_shape_area(&OV);
        r->bnd += mg_shape_perimeter(&OV);
    }
    if (!st && OM.n > 0) {
        st = an_bool(&UT, &OM, MG_BOOL_INTERSECTION, &tmp, err);
        if (!st)
            st = an_bool(&tmp, &US, MG_BOOL_DIFFERENCE, &tmp2, err);
        if (!st) {
            r->gap = mg_shape_area(&tmp2);
            r->bnd += mg_shape_perimeter(&tmp2);
        }
        mg_shape_free(&tmp);
        mg_shape_free(&tmp2);
    }
    (void)npairs;
    for (size_t i = 0; i < np; i++) {
        if (S)
            mg_shape_free(&S[i]);
        if (T)
            mg_shape_free(&T[i]);
    }
    free(S);
    free(T);
    mg_shape_free(&US);
    mg_shape_free(&UT);
    mg_shape_free(&OV);
    mg_shape_free(&OM);
    r->st = st;
    return st;
}

/* Only the pair overlaps (d == NULL in an_exact_metrics): the sections of a's parts and
 * the area of each pair's intersection; the assembly check's exact state test. With a
 * memo on a's parts, the sections and the intersections go through it under the keys of
 * exact_slice (KEY_PAIR of the parts' digests): the evaluation of the same model and the
 * checks of the optimiser's attempts share them, bit for bit. */
static mg_status pair_slice(const mg_eval *a, int A, double w, double ftol, const slice_keys *K, slice_res *r)
{
    const size_t np = a->nparts;
    mg_frame P;
    plane_frame(A, w, &P);
    mg_error *err = &r->err;
    mg_shape *S = calloc(np ? np : 1, sizeof *S), tmp = {0};
    mg_status st = S ? MG_OK : mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t i = 0; i < np && !st; i++)
        st = mg_eval_part_section(&a->parts[i], &P, ftol, &S[i], err);
    for (size_t x = 0; x < np && !st; x++)
        for (size_t y = x + 1; y < np && !st; y++) {
            if (S[x].n == 0 || S[y].n == 0)
                continue;
            st = keyed_bool(K, KEY_PAIR, K->pa, x, y, &P, ftol, &S[x], &S[y], MG_BOOL_INTERSECTION, &tmp, err);
            if (!st)
                r->pov[pair_index(x, y, np)] = mg_shape_area(&tmp);
            mg_shape_free(&tmp);
        }
    for (size_t i = 0; S && i < np; i++)
        mg_shape_free(&S[i]);
    free(S);
    r->st = st;
    return st;
}

typedef struct bpts {
    double *v;
    size_t n, cap;
} bpts;

static void bp_add(bpts *b, double x)
{
    if (!isfinite(x))
        return;
    if (b->n == b->cap) {
        size_t nc = b->cap ? 2 * b->cap : 64;
        double *nv = realloc(b->v, nc * sizeof *nv);
        if (!nv)
            return; /* fewer breakpoints only cost accuracy */
        b->v = nv;
        b->cap = nc;
    }
    b->v[b->n++] = x;
}

static int cmpd(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : (x > y ? 1 : 0);
}

/* classification of a prism relative to axis A: 0 parallel, 1 perpendicular, 2 oblique */
static int prism_kind(const mg_eval_part *p, const mg_prism *pr, int A)
{
    mg_vec3 n = mg_xform_rotate(&p->place, pr->frame.n);
    double c = fabs(mg_v3_get(n, A));
    if (c >= 1 - 1e-12)
        return 0;
    if (c <= 1e-12)
        return 1;
    return 2;
}

static bool shape_has_arc(const mg_shape *s)
{
    for (size_t l = 0; l < s->n; l++)
        for (size_t i = 0; i < s->loops[l].n; i++)
            if (s->loops[l].v[i].bulge != 0)
                return true;
    return false;
}

/* whether the arc passes the direction ang (radians) from its centre */
static bool arc_has_angle(const mg_arc *arc, double ang)
{
    double rel = arc->sweep >= 0 ? ang - arc->a0 : arc->a0 - ang;
    rel = fmod(rel, 2 * MG_PI);
    if (rel < 0)
        rel += 2 * MG_PI;
    return rel <= fabs(arc->sweep);
}

static void prism_breakpoints(const mg_eval_part *p, const mg_prism *pr, int A, bpts *b)
{
    mg_vec3 o = mg_xform_apply(&p->place, pr->frame.origin);
    mg_vec3 u = mg_xform_rotate(&p->place, pr->frame.u), v = mg_xform_rotate(&p->place, pr->frame.v);
    mg_vec3 n = mg_xform_rotate(&p->place, pr->frame.n);
    int kind = prism_kind(p, pr, A);
    double oA = mg_v3_get(o, A), uA = mg_v3_get(u, A), vA = mg_v3_get(v, A), nA = mg_v3_get(n, A);
    if (kind == 0) {
        bp_add(b, oA + pr->zlo * nA);
        bp_add(b, oA + pr->zhi * nA);
        return;
    }
    double zs[2] = {pr->zlo, isfinite(pr->zhi) ? pr->zhi : pr->zlo};
    for (size_t l = 0; l < pr->shape.n; l++) {
        const mg_loop *lp = &pr->shape.loops[l];
        for (size_t i = 0; i < lp->n; i++) {
            mg_vertex a = lp->v[i];
            for (int z = 0; z < (kind == 2 ? 2 : 1); z++)
                bp_add(b, oA + a.x * uA + a.y * vA + zs[z] * nA);
            mg_arc arc;
            if (a.bulge != 0 && mg_seg_arc(a, lp->v[(i + 1) % lp->n], &arc)) {
                double phi = atan2(vA, uA);
                for (int k = 0; k < 2; k++) {
                    double ang = phi + k * MG_PI;
                    if (arc_has_angle(&arc, ang)) {
                        double x = arc.c.x + arc.r * cos(ang), y = arc.c.y + arc.r * sin(ang);
                        for (int z = 0; z < (kind == 2 ? 2 : 1); z++)
                            bp_add(b, oA + x * uA + y * vA + zs[z] * nA);
                    }
                }
            }
        }
    }
}

/* Topology events of a perpendicular prism P (normal in the slice plane): its sections
 * are rectangles whose edges s = s_k(w) move with w. The area is not smooth where such an
 * edge passes a fixed vertex, an extreme point of a fixed arc, or the crossing of P's
 * floor with a fixed boundary (fixed = the sections of prisms parallel to the slices).
 * For each such value c of the coordinate along the edges' normal dh, the w at which
 * P's profile boundary reaches c is an event. */
typedef struct wprism { const mg_eval_part *p; const mg_prism *pr; int kind; } wprism;

static void world_frame(const wprism *q, mg_vec3 *o, mg_vec3 *u, mg_vec3 *v, mg_vec3 *n)
{
    mg_frame w = mg_frame_xform(&q->p->place, &q->pr->frame);
    *o = w.origin;
    *u = w.u;
    *v = w.v;
    *n = w.n;
}

static void perp_events(const wprism *P, const wprism *all, size_t nall, int A, bpts *b)
{
    mg_vec3 o, u, v, n;
    world_frame(P, &o, &u, &v, &n);
    double gx = mg_v3_get(u, A), gy = mg_v3_get(v, A);
    double gl = hypot(gx, gy);
    if (!(gl > 0.5))
        return;
    gx /= gl;
    gy /= gl;
    mg_vec3 dh = mg_v3_add(mg_v3_scale(u, -gy), mg_v3_scale(v, gx));
    double odh = mg_v3_dot(o, dh), oA = mg_v3_get(o, A);
    mg_ivals iv = {0};
    bpts cs = {0};
    for (size_t k = 0; k < nall; k++) {
        const wprism *Q = &all[k];
        if (Q->kind != 0)
            continue;
        mg_vec3 qo, qu, qv, qn;
        world_frame(Q, &qo, &qu, &qv, &qn);
        double hu = mg_v3_dot(qu, dh), hv = mg_v3_dot(qv, dh), h0 = mg_v3_dot(qo, dh);
        for (size_t l = 0; l < Q->pr->shape.n; l++) {
            const mg_loop *lp = &Q->pr->shape.loops[l];
            for (size_t i = 0; i < lp->n; i++) {
                mg_vertex a = lp->v[i];
                bp_add(&cs, h0 + a.x * hu + a.y * hv);
                mg_arc arc;
                if (a.bulge != 0 && mg_seg_arc(a, lp->v[(i + 1) % lp->n], &arc)) {
                    double phi = atan2(hv, hu);
                    for (int e = 0; e < 2; e++) {
                        double ang = phi + e * MG_PI;
                        if (arc_has_angle(&arc, ang))
                            bp_add(&cs, h0 + (arc.c.x + arc.r * cos(ang)) * hu + (arc.c.y + arc.r * sin(ang)) * hv);
                    }
                }
            }
        }
        /* P's floor plane (o + zlo n) crossing Q's profile boundary: the line
         * (qo + X qu + Y qv - o) . n = zlo in Q's profile plane */
        double nu = mg_v3_dot(qu, n), nv = mg_v3_dot(qv, n), n0 = mg_v3_dot(mg_v3_sub(qo, o), n);
        double nl = hypot(nu, nv);
        double zl[2] = {P->pr->zlo, P->pr->zhi};
        for (int z = 0; z < 2 && nl > 1e-12; z++) {
            if (!isfinite(zl[z]))
                continue;
            double off = (zl[z] - n0) / nl;
            mg_vec2 p0 = {nu / nl * off, nv / nl * off}, d = {-nv / nl, nu / nl};
            if (mg_shape_line(&Q->pr->shape, p0, d, &iv, NULL) != MG_OK)
                continue;
            for (size_t m = 0; m < 2 * iv.n; m++) {
                double X = p0.x + iv.t[m] * d.x, Y = p0.y + iv.t[m] * d.y;
                bp_add(&cs, h0 + X * hu + Y * hv);
            }
        }
    }
    /* every c: where does P's profile boundary reach the line (X, Y) . h = c - odh? */
    for (size_t k = 0; k < cs.n; k++) {
        double sc = cs.v[k] - odh;
        mg_vec2 p0 = {-gy * sc, gx * sc}, d = {gx, gy};
        if (mg_shape_line(&P->pr->shape, p0, d, &iv, NULL) != MG_OK)
            continue;
        for (size_t m = 0; m < 2 * iv.n; m++)
            bp_add(b, oA + iv.t[m]);
    }
    free(cs.v);
    mg_ivals_free(&iv);
}

int an_choose_axis(const mg_eval *a)
{
    int count[3] = {0, 0, 0};
    for (size_t i = 0; i < a->nparts; i++) {
        const mg_eval_part *p = &a->parts[i];
        for (size_t c = 0; c <= p->ncuts; c++) {
            const mg_prism *pr = c < p->ncuts ? &p->cuts[c] : &p->stock;
            mg_vec3 n = mg_xform_rotate(&p->place, pr->frame.n);
            for (int k = 0; k < 3; k++)
                if (fabs(mg_v3_get(n, k)) >= 1 - 1e-12)
                    count[k] += c < p->ncuts ? 2 : 1;
        }
    }
    int best = 2;
    for (int k = 0; k < 3; k++)
        if (count[k] > count[best])
            best = k;
    return best;
}

/* Position and weight of Gauss node x (weight gw on [-1, 1]) in [a, b]. For curved
 * sections (mode 2) the areas have square-root end point singularities (a line leaving
 * an arc tangentially): the smoothstep substitution w = a + (b - a)(3u^2 - 2u^3) makes
 * the integrand smooth at both ends. */
static double slice_pos(double a, double b, double x, double gw, int mode, double *wt)
{
    double u = 0.5 * (1 + x);
    if (mode == 2) {
        if (wt)
            *wt = 0.5 * gw * (b - a) * 6 * u * (1 - u);
        return a + (b - a) * u * u * (3 - 2 * u);
    }
    if (wt)
        *wt = 0.5 * gw * (b - a);
    return a + (b - a) * u;
}

mg_status an_exact_metrics(const mg_eval *a, const mg_eval *d, const mg_coupling_opts *o,
                           int A, const box3 *omega_pairs, size_t npairs, double wlo, double whi,
                               mg_coupling *out, mg_error *err)
{
    bpts b = {0};
    bp_add(&b, wlo);
    bp_add(&b, whi);
    int mode = 0; /* 0: all sections constant between breakpoints, 1: polynomial, 2: curved */
    bool oblique = false;
    const mg_eval *js[2] = {a, d};
    const int nj = d ? 2 : 1; /* d NULL: the pair overlaps of a only */
    for (int q = 0; q < nj; q++)
        for (size_t i = 0; i < js[q]->nparts; i++) {
            const mg_eval_part *p = &js[q]->parts[i];
            mg_vec3 lo, hi;
            mg_eval_part_bbox(p, &lo, &hi);
            bp_add(&b, mg_v3_get(lo, A));
            bp_add(&b, mg_v3_get(hi, A));
            for (size_t c = 0; c <= p->ncuts; c++) {
                const mg_prism *pr = c < p->ncuts ? &p->cuts[c] : &p->stock;
                prism_breakpoints(p, pr, A, &b);
                int k = prism_kind(p, pr, A);
                int m = k == 0 ? 0 : ((k == 1 && !shape_has_arc(&pr->shape)) ? 1 : 2);
                if (k == 2)
                    oblique = true;
                if (m > mode)
                    mode = m;
            }
        }
    {
        size_t nall = 0;
        for (int q = 0; q < nj; q++)
            for (size_t i = 0; i < js[q]->nparts; i++)
                nall += js[q]->parts[i].ncuts + 1;
        wprism *all = calloc(nall ? nall : 1, sizeof *all);
        if (all) {
            size_t m = 0;
            for (int q = 0; q < nj; q++)
                for (size_t i = 0; i < js[q]->nparts; i++) {
                    const mg_eval_part *p = &js[q]->parts[i];
                    for (size_t c = 0; c <= p->ncuts; c++) {
                        const mg_prism *pr = c < p->ncuts ? &p->cuts[c] : &p->stock;
                        all[m++] = (wprism){p, pr, prism_kind(p, pr, A)};
                    }
                }
            for (size_t k = 0; k < nall; k++)
                if (all[k].kind == 1)
                    perp_events(&all[k], all, nall, A, &b);
            free(all);
        }
    }
    for (size_t k = 0; k < npairs; k++)
        if (!box_is_empty(&omega_pairs[k])) {
            bp_add(&b, mg_v3_get(omega_pairs[k].lo, A));
            bp_add(&b, mg_v3_get(omega_pairs[k].hi, A));
        }
    qsort(b.v, b.n, sizeof *b.v, cmpd);
    /* clip to [wlo, whi], dedupe */
    double ext = whi - wlo;
    double tol = 1e-9 * (1 + fabs(wlo) + fabs(whi));
    double maxstep = o->max_step > 0 ? o->max_step : ext / 32;
    int ng = o->gauss > 0 ? o->gauss : (mode == 0 ? 1 : (mode == 1 || oblique ? 3 : 5));
    if (ng > 12)
        ng = 12;
    double gx[12], gw[12];
    an_gauss(ng, gx, gw);
    /* intervals */
    size_t nint = 0, capint = 0;
    double *iv = NULL;
    double prev = NAN;
    for (size_t k = 0; k < b.n; k++) {
        double x = b.v[k];
        if (x < wlo || x > whi)
            continue;
        if (!isnan(prev) && x - prev > tol) {
            int sub = 1;
            if (mode == 2 && x - prev > maxstep)
                sub = (int)ceil((x - prev) / maxstep);
            for (int s = 0; s < sub; s++) {
                if (nint == capint) {
                    capint = capint ? 2 * capint : 64;
                    double *ni = realloc(iv, 2 * capint * sizeof *ni);
                    if (!ni) {
                        free(iv);
                        free(b.v);
                        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
                    }
                    iv = ni;
                }
                iv[2 * nint] = prev + (x - prev) * s / sub;
                iv[2 * nint + 1] = prev + (x - prev) * (s + 1) / sub;
                nint++;
            }
        }
        if (isnan(prev) || x - prev > tol)
            prev = x;
    }
    free(b.v);
    size_t ns = nint * (size_t)ng;
    slice_res *res = calloc(ns ? ns : 1, sizeof *res);
    double *pbuf = calloc(2 * (ns ? ns : 1) * (npairs ? npairs : 1), sizeof *pbuf);
    if (!res || !pbuf) {
        free(res);
        free(pbuf);
        free(iv);
        return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    }
    for (size_t s = 0; s < ns; s++) {
        res[s].pov = pbuf + 2 * s * (npairs ? npairs : 1);
        res[s].pgap = res[s].pov + (npairs ? npairs : 1);
    }
    slice_keys K = {mg_eval_memo(a), NULL, NULL};
    if (K.memo) {
        K.pa = malloc(2 * (a->nparts ? a->nparts : 1) * sizeof *K.pa);
        K.pd = K.pa ? K.pa + a->nparts : NULL;
        K.memo = K.pa ? K.memo : NULL; /* without the digests: no memo, only time lost */
        for (size_t i = 0; K.pa && i < a->nparts; i++) {
            K.pa[i] = part_digest(&a->parts[i]);
            if (d)
                K.pd[i] = part_digest(&d->parts[i]);
        }
    }
#pragma omp parallel for schedule(dynamic, 1)
    for (long s = 0; s < (long)ns; s++) {
        size_t k = (size_t)s / (size_t)ng, g = (size_t)s % (size_t)ng;
        double w = slice_pos(iv[2 * k], iv[2 * k + 1], gx[g], gw[g], mode, NULL);
        double ftol = o->flatten_tol > 0 ? o->flatten_tol : 1e-3;
        if (d)
            exact_slice(a, d, A, w, omega_pairs, npairs, ftol, &K, &res[s]);
        else
            pair_slice(a, A, w, ftol, &K, &res[s]);
    }
    free(K.pa);
    mg_status st = MG_OK;
    for (size_t s = 0; s < ns; s++) {
        if (res[s].st) {
            st = res[s].st;
            if (err)
                *err = res[s].err;
            break;
        }
        size_t k = s / (size_t)ng, g = s % (size_t)ng;
        double wt;
        (void)slice_pos(iv[2 * k], iv[2 * k + 1], gx[g], gw[g], mode, &wt);
        out->overlap += wt * res[s].overlap;
        out->gap += wt * res[s].gap;
        out->deviation += wt * res[s].dev;
        out->violation_area += wt * res[s].bnd;
        for (size_t p = 0; p < npairs; p++) {
            out->pairs[p].overlap += wt * res[s].pov[p];
            out->pairs[p].gap += wt * res[s].pgap[p];
        }
    }
    out->slices = ns;
    free(res);
    free(pbuf);
    free(iv);
    return st;
}
