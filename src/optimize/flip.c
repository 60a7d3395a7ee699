/* The flip-open stage: maximal millable cuts that open no gap (docs/optimize.md).
 *
 * Start from MO (every cut removes C_i = open(f_i, r_i), so every part holds at least its
 * design and the only violation is overlap). Then, cut by cut (Gauss-Seidel), grow C_i to
 *        C_i' = C_i ∪ open(W_i - U_i, r_i)
 * where W_i = dilate(f_i, 2 r_i) keeps the cut near its design and U_i, the "unsafe"
 * region, is the union over heights h along the cut's normal (from its floor to the top
 * of its part) of the places where part k (without cut i) holds material that no other
 * part holds:  U_i = ∪_h (K_h - O_h). Removing anything outside U_i from part k either
 * removes nothing (k holds no material there) or removes material another part also
 * holds (an overlap), so the gap stays zero and the overlap can only shrink; a union of
 * r-open sets is r-open, so every C_i' is millable as written, and since C_i' is a prism
 * from the tool side (z >= -depth) the tool never passes through kept material.
 *
 * Pass 1 also forbids removing part k's own design material (U_i gets K_h ∩ D_h): it
 * only resolves overlaps the bit can reach through the air or through the cut's own
 * residual. Later passes allow it (the "flip": the part that owns the material by
 * design gives it up because the other part cannot remove its residual), as ODF does,
 * but only where the result stays millable. Heights: every 0.5 mm, plus just above and
 * below every height where a section can change (floors of parallel cuts, extents of
 * the others), so thin layers are not missed. */
#include "analysis/an_internal.h"
#include "optimize/flip.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define FLIP_STEP 0.5     /* mm between sampled heights */
#define FLIP_EVENT 2e-4   /* mm: samples this far either side of an event height */
#define FLIP_PASSES 4     /* pass 1 (no own design) + up to 3 flip passes */

static mg_frame world_frame(const mg_an_part *p, const mg_frame *f)
{
    mg_frame w;
    w.origin = mg_xform_apply(&p->place, f->origin);
    w.u = an_rot(&p->place, f->u);
    w.v = an_rot(&p->place, f->v);
    w.n = an_rot(&p->place, f->n);
    return w;
}

typedef struct hlist {
    double *h;
    size_t n, cap;
} hlist;

static mg_status hpush(hlist *l, double h, mg_error *err)
{
    if (l->n == l->cap) {
        size_t nc = l->cap ? 2 * l->cap : 64;
        double *nh = realloc(l->h, nc * sizeof *nh);
        if (!nh)
            return mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
        l->h = nh;
        l->cap = nc;
    }
    l->h[l->n++] = h;
    return MG_OK;
}

static int cmp_dbl(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Projections onto the line (o, n) of the corners of a prism's 3D box (z clipped to the
 * part's box): the heights where the prism can start or stop meeting a plane. */
static mg_status prism_events(const mg_an_part *p, const mg_prism *pr, mg_vec3 o, mg_vec3 n, double lo, double hi,
                              hlist *l, mg_error *err)
{
    if (pr->shape.n == 0)
        return MG_OK;
    mg_frame w = world_frame(p, &pr->frame);
    double span = an_dot3(an_sub3(p->hi, p->lo), (mg_vec3){1, 1, 1}) + 1.0;
    double zhi = isfinite(pr->zhi) ? pr->zhi : pr->zlo + span;
    if (fabs(an_dot3(w.n, n)) > 1.0 - 1e-9) {
        /* parallel: only its floor and top are events */
        double zs[2] = {pr->zlo, zhi};
        for (int k = 0; k < 2; k++) {
            mg_vec3 q = an_add3(w.origin, an_scale3(w.n, zs[k]));
            double h = an_dot3(an_sub3(q, o), n);
            for (int s = -1; s <= 1; s += 2)
                if (h + s * FLIP_EVENT > lo && h + s * FLIP_EVENT < hi) {
                    mg_status st = hpush(l, h + s * FLIP_EVENT, err);
                    if (st)
                        return st;
                }
        }
        return MG_OK;
    }
    for (int c = 0; c < 8; c++) {
        double x = c & 1 ? pr->bbox.maxx : pr->bbox.minx, y = c & 2 ? pr->bbox.maxy : pr->bbox.miny;
        double z = c & 4 ? zhi : pr->zlo;
        mg_vec3 q = an_add3(an_add3(w.origin, an_scale3(w.u, x)), an_add3(an_scale3(w.v, y), an_scale3(w.n, z)));
        double h = an_dot3(an_sub3(q, o), n);
        for (int s = -1; s <= 1; s += 2)
            if (h + s * FLIP_EVENT > lo && h + s * FLIP_EVENT < hi) {
                mg_status st = hpush(l, h + s * FLIP_EVENT, err);
                if (st)
                    return st;
            }
    }
    return MG_OK;
}

/* Heights (cut frame z) at which the unsafe region of cut ci of part k is sampled. */
static mg_status cut_heights(const mg_an_joint *a, size_t k, size_t ci, hlist *l, mg_error *err)
{
    const mg_an_part *p = &a->parts[k];
    const mg_prism *pr = &p->cuts[ci];
    mg_frame w = world_frame(p, &pr->frame);
    /* from the floor to the top of the part along n */
    double top = -HUGE_VAL;
    for (int c = 0; c < 8; c++) {
        mg_vec3 q = {c & 1 ? p->hi.x : p->lo.x, c & 2 ? p->hi.y : p->lo.y, c & 4 ? p->hi.z : p->lo.z};
        q = mg_xform_apply(&p->place, q);
        top = fmax(top, an_dot3(an_sub3(q, w.origin), w.n));
    }
    double lo = pr->zlo, hi = isfinite(pr->zhi) ? fmin(pr->zhi, top) : top;
    l->n = 0;
    if (!(hi > lo))
        return MG_OK;
    size_t nstep = (size_t)ceil((hi - lo) / FLIP_STEP);
    if (nstep < 1)
        nstep = 1;
    mg_status st = MG_OK;
    for (size_t s = 0; s < nstep && !st; s++)
        st = hpush(l, lo + ((double)s + 0.5) * (hi - lo) / (double)nstep, err);
    for (size_t m = 0; m < a->nparts && !st; m++) {
        const mg_an_part *q = &a->parts[m];
        st = prism_events(q, &q->stock, w.origin, w.n, lo, hi, l, err);
        for (size_t c = 0; c < q->ncuts && !st; c++)
            st = prism_events(q, &q->cuts[c], w.origin, w.n, lo, hi, l, err);
    }
    if (st)
        return st;
    qsort(l->h, l->n, sizeof *l->h, cmp_dbl);
    size_t o = 0;
    for (size_t i = 0; i < l->n; i++)
        if (o == 0 || l->h[i] - l->h[o - 1] > 1e-6)
            l->h[o++] = l->h[i];
    l->n = o;
    return MG_OK;
}

/* Unsafe region of cut ci of part k (cut frame coordinates), clipped to the box `clip`.
 * `design` (may be NULL): also forbid part k's design material. */
static mg_status unsafe_region(mg_an_joint *a, const mg_an_joint *design, size_t k, size_t ci, const mg_shape *clip,
                               mg_shape *out, mg_error *err)
{
    memset(out, 0, sizeof *out);
    mg_an_part *p = &a->parts[k];
    mg_prism *pr = &p->cuts[ci];
    hlist hl = {0};
    mg_status st = cut_heights(a, k, ci, &hl, err);
    mg_shape hidden = pr->shape; /* part k without cut i */
    pr->shape = (mg_shape){0};
    mg_frame w = world_frame(p, &pr->frame);
    for (size_t s = 0; s < hl.n && !st; s++) {
        mg_frame pl = w;
        pl.origin = an_add3(w.origin, an_scale3(w.n, hl.h[s]));
        mg_shape K = {0}, O = {0}, U = {0};
        st = mg_an_part_section(a, k, &pl, 1e-3, &K, err);
        if (!st && K.n)
            st = an_bool_acc(&K, clip, MG_BOOL_INTERSECTION, err);
        for (size_t m = 0; m < a->nparts && !st && K.n; m++) {
            if (m == k)
                continue;
            mg_shape S = {0};
            st = mg_an_part_section(a, m, &pl, 1e-3, &S, err);
            if (!st && S.n)
                st = an_bool_acc(&O, &S, MG_BOOL_UNION, err);
            mg_shape_free(&S);
        }
        if (!st && K.n && design) {
            /* others' material that k's design does not hold is all k may remove */
            mg_shape D = {0};
            st = mg_an_part_section(design, k, &pl, 1e-3, &D, err);
            if (!st && D.n && O.n)
                st = an_bool_acc(&O, &D, MG_BOOL_DIFFERENCE, err);
            mg_shape_free(&D);
        }
        if (!st && K.n)
            st = an_bool(&K, &O, MG_BOOL_DIFFERENCE, &U, err);
        if (!st && U.n)
            st = an_bool_acc(out, &U, MG_BOOL_UNION, err);
        mg_shape_free(&K);
        mg_shape_free(&O);
        mg_shape_free(&U);
    }
    pr->shape = hidden;
    free(hl.h);
    if (st)
        mg_shape_free(out);
    return st;
}

/* One update of cut ci of part k; *grew: its area grew by more than 1e-6 mm^2. */
static mg_status grow_cut(mg_an_joint *a, const mg_an_joint *design, const mg_shape *f, double r, size_t k, size_t ci,
                          bool own, bool *grew, mg_error *err)
{
    *grew = false;
    mg_prism *pr = &a->parts[k].cuts[ci];
    mg_shape W = {0}, box = {0}, U = {0}, A = {0}, C = {0}, N = {0};
    mg_status st = mg_shape_dilate(f, 2.0 * r, &W, err);
    if (!st && W.n == 0)
        goto done;
    if (!st) {
        mg_bbox2 b = mg_shape_bbox(&W);
        st = an_rect_shape(b.minx - 1.0, b.miny - 1.0, b.maxx + 1.0, b.maxy + 1.0, &box, err);
    }
    if (!st)
        st = unsafe_region(a, own ? NULL : design, k, ci, &box, &U, err);
    if (!st)
        st = an_bool(&W, &U, MG_BOOL_DIFFERENCE, &A, err);
    if (!st && A.n)
        st = mg_shape_open(&A, r, &C, err);
    if (!st && C.n)
        st = an_bool(&pr->shape, &C, MG_BOOL_UNION, &N, err);
    if (!st && C.n) {
        double a0 = mg_shape_area(&pr->shape), a1 = mg_shape_area(&N);
        if (a1 > a0 + 1e-6) {
            mg_shape_free(&pr->shape);
            pr->shape = N;
            N = (mg_shape){0};
            pr->bbox = mg_shape_bbox(&pr->shape);
            *grew = true;
        }
    }
done:
    mg_shape_free(&W);
    mg_shape_free(&box);
    mg_shape_free(&U);
    mg_shape_free(&A);
    mg_shape_free(&C);
    mg_shape_free(&N);
    return st;
}

mg_status opt_flip(const mg_joint *j, double r, mg_joint *out, opt_flip_report *rep, mg_error *err)
{
    memset(rep, 0, sizeof *rep);
    mg_an_joint *a = NULL, *design = NULL;
    mg_status st = mg_an_build(j, r, 0, 0.0, &a, err); /* cuts = open(f_i, r_i): MO */
    if (!st)
        st = mg_an_build(j, 0.0, MG_AN_EXACT, 0.0, &design, err);
    mg_shape *f = NULL;
    size_t ncut = 0;
    for (size_t k = 0; k < j->nparts; k++)
        ncut += j->parts[k].ncuts;
    if (!st && !(f = calloc(ncut + 1, sizeof *f)))
        st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    for (size_t k = 0, g = 0; k < j->nparts && !st; k++)
        for (size_t c = 0; c < j->parts[k].ncuts && !st; c++, g++)
            st = mg_shape_copy(&f[g], &design->parts[k].cuts[c].shape, err);
    for (int pass = 0; pass < FLIP_PASSES && !st; pass++) {
        bool any = false;
        for (size_t k = 0, g = 0; k < j->nparts && !st; k++)
            for (size_t c = 0; c < j->parts[k].ncuts && !st; c++, g++) {
                double rc = mg_cut_radius(j, &j->parts[k].cuts[c], r);
                if (!(rc > 0.0) || f[g].n == 0)
                    continue;
                bool grew = false;
                st = grow_cut(a, design, &f[g], rc, k, c, pass > 0, &grew, err);
                if (grew) {
                    any = true;
                    rep->grown++;
                }
            }
        rep->passes = pass + 1;
        if (!any && pass > 0)
            break;
    }
    /* write every grown or opened cut back as dilate(erode(C), r) = C (C is r-open) */
    for (size_t k = 0, g = 0; k < j->nparts && !st; k++)
        for (size_t c = 0; c < j->parts[k].ncuts && !st; c++, g++) {
            double rc = mg_cut_radius(j, &j->parts[k].cuts[c], r);
            mg_cut *cut = &out->parts[k].cuts[c];
            if (!(rc > 0.0))
                continue;
            mg_shape path = {0};
            st = mg_shape_erode(&a->parts[k].cuts[c].shape, rc, &path, err);
            if (!st && path.n == 0) {
                st = opt_wrap_open(cut, rc, err); /* nothing millable: it removes nothing */
            } else if (!st) {
                mg_csg *prof = opt_dilated_profile(&path, rc);
                if (!prof)
                    st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
                else {
                    mg_csg_free(cut->profile);
                    cut->profile = prof;
                }
            }
            mg_shape_free(&path);
        }
    for (size_t g = 0; f && g < ncut; g++)
        mg_shape_free(&f[g]);
    free(f);
    mg_an_free(a);
    mg_an_free(design);
    return st;
}
